"""The session 12 run (structured TD3, one env per run) beside session 2's 20-envs-per-run
program and session 10's cut-off one-env run: the rows docs/RESULTS.md quotes. From the
repository root:

    python docs/data/gpu_session12/T/compare_envs.py
"""

import json
from pathlib import Path

import numpy as np

from mjx_quad import curves

DATA = Path(__file__).resolve().parents[2]
one_env = json.loads((DATA / "gpu_session12/T/run_folder/curves.json").read_text())
twenty = json.loads((DATA / "gpu_session2/td3/results.json").read_text())
twenty = twenty["policies"]["structured"]["runs"]["early_stop"]
session10 = json.loads((DATA / "gpu_session10/T/partial_structured.json").read_text())

runs = {"1 env": one_env, "20 envs": twenty}
returns = {name: np.array(run["eval_returns"]) for name, run in runs.items()}
steps = np.array(one_env["eval_steps"][0])  # both evaluate every 5000 env steps per run

print("env steps | " + " | ".join(f"{name}: mean (best)" for name in runs))
for i in range(9, len(steps), 10):
    cells = [f"{r[:, i].mean():.0f} ({r[:, i].max():.0f})" for r in returns.values()]
    print(f"{steps[i]} | " + " | ".join(cells))
for name, r in returns.items():
    mean = r.mean(axis=0)
    rises = [curves.rise_step(steps, seed) for seed in r]
    print(
        f"{name}: highest 5-seed mean {mean.max():.1f} at {steps[mean.argmax()]}, "
        f"per seed {np.round(r.max(axis=1)).tolist()}, first >= 700 per seed {rises}, "
        f"spread at 3e5 {r[:, -1].std():.0f}, mean over the second half {r[:, 30:].mean():.0f}"
    )
print(
    "seed 0 at 5000 steps: session 10's rise_steps.py "
    f"{session10['eval_returns'][0][0]:.1f}, session 12's CLI {returns['1 env'][0, 0]:.1f}"
)
