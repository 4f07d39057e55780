"""Which planner parameter holds a gait up? A highly structured study's best actors with their
actions changed by name (every gain at its top, k_T halved, the hand-set trot's action, ...).

`mjx_quad.analysis.study.action_changes` does the work (its docstring says how).

    python benchmarks/planner_action_changes.py --study results/gaits/bound
    python benchmarks/planner_action_changes.py --study results/gaits/pronk --velocity 2
"""

from mjx_quad.analysis.study.action_changes import main

if __name__ == "__main__":
    main()
