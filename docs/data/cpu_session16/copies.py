"""Session 16: the copy instructions in the compiled structured TD3 chunk (CPU HLO), for the
commit whose mjx_quad is imported: `PYTHONPATH=<checkout> python copies.py LABEL`."""

import inspect
import re
import sys

import jax
import numpy as np

from mjx_quad.config import TrainConfig
from mjx_quad.sharding import sharded_programs
from mjx_quad.trainer import make_train, seed_keys

cfg = TrainConfig(policy="structured", num_envs=20, seeds=2, progress=False)
training = make_train(cfg)
keys = seed_keys(cfg)
init, chunk, _ = sharded_programs(training, keys)
shapes = jax.eval_shape(init, keys)
args = (shapes,)
if len(inspect.signature(training.run_chunk).parameters) == 2:  # from d269694 on
    args = (shapes, jax.ShapeDtypeStruct((), np.int32))
text = chunk.lower(*args).compile().as_text()
copies = []
for m in re.finditer(r"= (\w+)\[([\d,]*)\][^ ]* copy\(", text):
    elements = int(np.prod([int(d) for d in m.group(2).split(",") if d]))
    copies.append((elements, m.group(1), m.group(2)))
copies.sort(reverse=True)
total = sum(c[0] for c in copies)
print(sys.argv[1], "copies:", len(copies), "elements copied (per execution of each):", total)
print(" largest:", copies[:6])
