"""Where a control step's time goes: the physics step against the env's own XLA work around it.

`mjx_quad.run.step_parts` does the work (its docstring says how).

    python benchmarks/env_step_parts.py --batch-sizes 1,256 --steps 100 --repeats 3
"""

import mjx_quad  # noqa: F401  # isort: skip  (first: quiets mujoco-mjx's Warp lines)

from mjx_quad.run.step_parts import main

if __name__ == "__main__":
    main()
