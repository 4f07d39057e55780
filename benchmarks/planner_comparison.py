"""The residual policy beside the highly structured one, with intervals over seeds; see
`mjx_quad.analysis.study.planner_policies`.

python benchmarks/planner_comparison.py results/planner_highly_structured results/planner_residual
"""

from mjx_quad.analysis.study.planner_policies import main

if __name__ == "__main__":
    main()
