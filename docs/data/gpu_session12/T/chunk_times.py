"""The session 12 run's chunk times, read from its TensorBoard event times, and how they follow
the best seed's evaluation return. Run from the repository root:

    python docs/data/gpu_session12/T/chunk_times.py
"""

import json
from pathlib import Path

import numpy as np

from mjx_quad.run_folder import read_tensorboard

RUN = Path(__file__).resolve().parent / "run_folder"
EVAL_EVERY = 5000

events = read_tensorboard(RUN)["eval_return/mean"]  # one event per evaluation, two files
written = {step: wall for step, _, wall in events}
steps = sorted(written)
neighbours = list(zip(steps[:-1], steps[1:], strict=True))
# a chunk's time: from the previous evaluation's event to its own. Three of the 60 have none:
# the first, and the two on either side of step 145 000, whose event the first command lost.
ends = [b for a, b in neighbours if b - a == EVAL_EVERY]
seconds = np.array([written[b] - written[b - EVAL_EVERY] for b in ends])
returns = np.array(json.loads((RUN / "curves.json").read_text())["eval_returns"])
best = np.array([returns[:, b // EVAL_EVERY - 1].max() for b in ends])

print(
    f"{len(seconds)} chunks timed: {seconds.min():.1f}-{seconds.max():.1f} s, "
    f"median {np.median(seconds):.1f} s"
)
first, last = seconds[:10].mean(), seconds[-10:].mean()
print(f"mean of the first ten {first:.2f} s, of the last ten {last:.2f} s")
print(f"correlation with the best seed's evaluation return: {np.corrcoef(seconds, best)[0, 1]:.2f}")
print(
    "chunks under 14.5 s end at steps",
    [int(b) for b, s in zip(ends, seconds, strict=True) if s < 14.5],
)
print("best returns of the first six evaluations", np.round(returns[:, :6].max(axis=0)).tolist())
gap = [(a, b) for a, b in neighbours if b - a > EVAL_EVERY]
for a, b in gap:
    print(f"between step {a} (first command) and {b} (second): {written[b] - written[a]:.1f} s")
