"""Structured TD3 at 20 envs per run with fewer updates per env step, beside the paper's ratio
(session 2's H100 program): the rows docs/RESULTS.md and docs/PERFORMANCE.md quote. From the
repository root, with any number of `label=path/to/results.json` arguments after the defaults:

    python docs/data/cpu_session13/compare_utd.py [label=results.json ...]
"""

import json
import sys
from pathlib import Path

import numpy as np

DATA = Path(__file__).resolve().parents[1]
RUNS = {"UTD 1, minibatch 100 (session 2, H100)": DATA / "gpu_session2/td3/results.json"}
RUNS |= {
    "UTD 0.05, minibatch 100 (CPU)": DATA / "cpu_session13/utd005_structured/results.json",
    "UTD 0.25, minibatch 100 (CPU, early stop only)": DATA
    / "cpu_session13/utd025_structured/results.json",
    "UTD 0.05, minibatch 2000 (H100)": DATA / "gpu_session13/U1/utd005_b2000_whole/results.json",
}
RUNS |= dict(arg.split("=", 1) for arg in sys.argv[1:])

for label, path in RUNS.items():
    path = Path(path)
    if not path.exists():
        print(f"{label}: {path} not found, skipped")
        continue
    result = json.loads(path.read_text())
    meta, structured = result["meta"], result["policies"]["structured"]
    chunks = np.diff([0.0, *structured["chunk_end_s"]])
    print(
        f"## {label}: {meta['device']}, {meta.get('updates_per_step', 1.0):g} updates per env "
        f"step, minibatch {meta.get('batch_size', 100)}; compile {structured['compile_s']:.1f} s, "
        f"training {structured['chunk_end_s'][-1]:.1f} s, median chunk {np.median(chunks):.2f} s"
    )
    for cost, run in structured["runs"].items():
        table = structured["table"][cost]  # what rise_steps.py computed for its Table II
        returns, steps = np.array(run["eval_returns"]), np.array(run["eval_steps"][0])
        mean = returns.mean(axis=0)
        at = {s: f"{mean[i]:.0f}" for i, s in enumerate(steps) if s in (100_000, 200_000, 300_000)}
        print(
            f"- {cost}: highest 5-seed mean {table['highest_reward']:.1f} at "
            f"{steps[mean.argmax()]}; mean at 1e5/2e5/3e5 {'/'.join(at.values())}; highest per "
            f"seed {np.round(table['highest_reward_per_seed']).astype(int).tolist()}; first >= 700 "
            f"per seed {table['rise_steps_per_seed']}"
        )
