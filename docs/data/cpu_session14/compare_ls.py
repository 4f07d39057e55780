"""The highly structured policy (one-step DDPG, early stop, 10 envs per run, 0.005 s x 2) at 2
line-search iterations per Newton iteration against MJX's 8: the rows docs/RESULTS.md and
docs/PERFORMANCE.md quote, from the runs' stored Table II figures. From the repository root:

    python docs/data/cpu_session14/compare_ls.py
"""

import json
from pathlib import Path

import numpy as np

DATA = Path(__file__).resolve().parents[1]
THRESHOLD = 700.0  # the rise threshold of rise_steps.py (DESIGN.md)
GROUPS = {
    f"{n} line-search iterations (CPU)": [f"cpu_session14/hs_seed{s}_ls{n}" for s in range(4)]
    for n in (8, 2)
} | {
    "2 line-search iterations (H100)": ["gpu_session14/HS/hs_ls2"],
}

for label, folders in GROUPS.items():
    print(f"## {label}")
    curves, rises, highest = [], [], []
    for folder in folders:
        result = json.loads((DATA / folder / "results.json").read_text())
        policy = result["policies"]["highly_structured"]
        table = policy["table"]["early_stop"]  # what rise_steps.py computed for its Table II
        run = policy["runs"]["early_stop"]
        returns, steps = np.array(run["eval_returns"]), np.array(run["eval_steps"][0])
        chunks = np.diff([0.0, *policy["chunk_end_s"]])
        print(
            f"- base seed {policy['config']['seed']}, {result['meta']['device']}: highest 5-seed "
            f"mean {table['highest_reward']:.2f}; first >= {THRESHOLD:.0f} per seed "
            f"{table['rise_steps_per_seed']}; highest per seed "
            f"{np.round(table['highest_reward_per_seed']).astype(int).tolist()}; training "
            f"{policy['chunk_end_s'][-1]:.1f} s, median chunk {np.median(chunks):.2f} s"
        )
        curves.append(returns)
        rises += table["rise_steps_per_seed"]
        highest += table["highest_reward_per_seed"]
    reached = [r for r in rises if r is not None]
    mean = np.concatenate(curves).mean(axis=0)
    first = next((int(s) for s, m in zip(steps, mean, strict=True) if m >= THRESHOLD), "never")
    print(
        f"- all {len(rises)} seeds: {len(reached)} reach {THRESHOLD:.0f} (median step "
        f"{np.median(reached) if reached else float('nan'):.0f}); mean of the highest per seed "
        f"{np.mean(highest):.1f}; highest {len(rises)}-seed mean {mean.max():.1f} (first >= "
        f"{THRESHOLD:.0f}: {first})"
    )
