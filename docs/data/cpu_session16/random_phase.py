"""Session 16: each chunk of a small TD3 program, timed, with its eval returns, for the commit
whose mjx_quad is imported (run it with PYTHONPATH=<checkout>). Before d269694 a chunk in the
random phase computed its updates and masked them; from d269694 on, a lax.cond on the shared
chunk index skips them. Writes one JSON line per run to --out.

    PYTHONPATH=<checkout> python random_phase.py --label new --out results.jsonl
"""

import argparse
import dataclasses
import inspect
import json
import time

import jax
import numpy as np

from mjx_quad.config import TrainConfig
from mjx_quad.sharding import compile_chunk, sharded_programs
from mjx_quad.trainer import make_train, seed_keys

p = argparse.ArgumentParser()
p.add_argument("--label", required=True)
p.add_argument("--out", required=True)
p.add_argument("--policy", default="structured")
p.add_argument("--overlap-evaluation", action="store_true")
args = p.parse_args()

cfg = TrainConfig(
    policy=args.policy,
    num_envs=4,
    eval_every=400,
    total_steps=2400,
    random_steps=800,
    eval_episodes=2,
    seeds=2,
    buffer_size=4000,
    progress=False,
    overlap_evaluation=args.overlap_evaluation,
)
cfg = dataclasses.replace(cfg, task=dataclasses.replace(cfg.task, episode_steps=100))
training = make_train(cfg)
keys = seed_keys(cfg)
init, chunk, _ = sharded_programs(training, keys)
state = init(keys)
start = time.perf_counter()
compiled = compile_chunk(chunk, state)
compile_s = time.perf_counter() - start
takes_index = len(inspect.signature(training.run_chunk).parameters) == 2
chunk_s = []
for i in range(training.num_chunks):
    start = time.perf_counter()
    state = jax.block_until_ready(compiled(state, np.int32(i)) if takes_index else compiled(state))
    chunk_s.append(time.perf_counter() - start)
row = {
    "label": args.label,
    "policy": args.policy,
    "overlap_evaluation": args.overlap_evaluation,
    "compile_s": compile_s,
    "chunk_s": chunk_s,
    "eval_returns": np.asarray(state.progress.eval_returns).tolist(),
    "agent_steps": np.asarray(state.agent.steps).tolist(),
    "device": jax.devices()[0].device_kind,
    "jax": jax.__version__,
}
with open(args.out, "a") as f:
    f.write(json.dumps(row) + "\n")
print(args.label, "compile", f"{compile_s:.1f}", "chunks", " ".join(f"{t:.2f}" for t in chunk_s))
