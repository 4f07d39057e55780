"""The study: its protocol and flags (`protocol`), the pipeline that trains, evaluates and writes
it (`pipeline`), its table and figures (`table`, `figures`), and the studies built on it: each
planner gait (`gait_study`), many seeds (`seeds`), the push sweep of its best actors
(`push_study`) and planner policies side by side (`planner_policies`). Part of `analysis`: may
import the rest of `analysis`, `run`, `learn`, `sim` and the base modules. This `__init__`
re-exports the API `benchmarks/rise_steps.py` and the tests use.

The paper's Table II and Figures 3-5 by one command: train, evaluate, tabulate, plot.

For each policy, both cost functions (early stop off and on) x `--seeds` seeds train in ONE
jitted program (`early_stop` is a traced value, so the 2N runs are one vmapped batch); the
direct and structured policies share one (`protocol.programs`: a padded action space, the policy
a traced value, unless --separate-programs), so Table II is two programs. The host
drives it chunk by chunk (one chunk = `--eval-every` env steps per run and its evaluation) only
to time it: compile is timed apart, and the rise time is the wall time from the first chunk to
the chunk at which the seed-mean curve reaches 700. Afterwards the best actor of each early-stop
seed runs the disturbance test and the constant-speed gait run (`mjx_quad.analysis.evaluate`), with
the push on the torso (the paper) and on every body (the authors' code).

Writes to `--out`: table2.md (ours beside the paper's), results.json (everything, curves and
rollouts included), best_actors.npz, fig3_learning_curves.png, fig4_disturbance.png,
fig5_orbits.png.

    python benchmarks/rise_steps.py                 # GPU: 3 policies x 10 seeds x 3e5 steps
    python benchmarks/rise_steps.py --policies highly_structured --seeds 2 --total-steps 2e4

On a CPU the defaults shrink to 2 seeds x 15 000 steps (the first 10 000 are random actions,
so this only shows the pipeline run end to end; pass the flags above for real numbers).
`--replot results.json` redraws the table and figures from an earlier run without training.
`--overlap-compile` (MJX-JAX only) compiles the next program on a worker thread while the
current one trains and is evaluated, so only the first compile is waited for (the rise times
of all but the last program are then measured while the host also compiles).
"""

from mjx_quad.analysis.study.figures import figures
from mjx_quad.analysis.study.pipeline import (
    compile_program,
    compiled_in_turn,
    main,
    study_program,
    train_program,
)
from mjx_quad.analysis.study.protocol import (
    COST_FUNCTIONS,
    POLICIES,
    check_args,
    parse_args,
    parser,
    policy_program,
    programs,
    resolve_defaults,
    run_groups,
    train_config,
)
from mjx_quad.analysis.study.table import PAPER, curve_table, load_results, markdown

__all__ = [
    "COST_FUNCTIONS",
    "PAPER",
    "POLICIES",
    "check_args",
    "compile_program",
    "compiled_in_turn",
    "curve_table",
    "figures",
    "load_results",
    "main",
    "markdown",
    "parse_args",
    "parser",
    "policy_program",
    "programs",
    "resolve_defaults",
    "run_groups",
    "study_program",
    "train_config",
    "train_program",
]
