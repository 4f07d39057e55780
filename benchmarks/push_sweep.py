"""Push robustness sweep of a study's best actors (`mjx_quad.analysis.push_recovery`): survival
rate and recovery time vs push magnitude, duration and direction, with 95 % intervals over seeds.

`mjx_quad.analysis.study.push_study` does the work (its docstring says how).

    python benchmarks/push_sweep.py --study results/rise_steps
    python benchmarks/push_sweep.py --study results/rise_steps --magnitudes 10,50,100
"""

from mjx_quad.analysis.study.push_study import main

if __name__ == "__main__":
    main()
