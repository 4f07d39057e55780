"""Time of one vmapped TD3 update at each network matmul precision, for several run counts.

For each `--runs` count R and each precision of `matmul_precision`: R TD3 agents of the
structured policy's shapes (26 observations, 20 actions, 400-300 networks, minibatch 100) and a
replay buffer per run filled with random transitions; `--updates` updates in a `lax.scan` as the
trainer runs them (the actor step on every second update), vmapped over the runs, compiled ahead
of time, warmed up, timed `--repeats` times with `block_until_ready`; the median per update and
the TFLOP/s it implies (XLA's count of one update's operations) are reported.

    python benchmarks/update_precision.py --runs 1,20,256,1024
"""

import argparse
import json
import statistics
import time
from collections.abc import Sequence
from pathlib import Path

import jax
import jax.numpy as jnp

from mjx_quad.errors import exit_bad_input, exit_unless_path_kind
from mjx_quad.learn.acting import at_network_precision
from mjx_quad.learn.agents import lean_buffer, td3
from mjx_quad.learn.config import NETWORK_PRECISIONS, TrainConfig
from mjx_quad.learn.make_train import td3_update, td3_updates
from mjx_quad.run.measuring import comma_list
from mjx_quad.run.validation import validate
from mjx_quad.sim.env import OBSERVATION_SIZE, V_D_INDEX

ACTION_SIZE = 20  # the structured policy's
BUFFER_ROWS = 10_000  # per run: enough to sample from, small enough for 1024 runs


def parse_args(argv: Sequence[str] | None = None) -> argparse.Namespace:
    """--runs, --precisions, --updates, --repeats, --out."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--runs", default="1,20,256,1024", help="comma list of vmapped runs")
    p.add_argument("--precisions", default=",".join(NETWORK_PRECISIONS), help="comma list")
    p.add_argument("--updates", type=int, default=100, help="updates per timed call")
    p.add_argument("--repeats", type=int, default=5)
    p.add_argument("--out", default="results/update_precision.json")
    args = p.parse_args(argv)
    args.runs = comma_list("--runs", args.runs)
    args.precisions = comma_list("--precisions", args.precisions, NETWORK_PRECISIONS)
    if args.updates < 2 or args.repeats < 1:
        exit_bad_input("--updates must be at least 2 and --repeats at least 1")
    return args


def filled_buffer(key: jax.Array) -> lean_buffer.LeanBufferState:
    """One run's buffer with BUFFER_ROWS random transitions of one env."""
    obs_key, action_key = jax.random.split(key)
    buffer = lean_buffer.init(BUFFER_ROWS, 1, jnp.zeros(OBSERVATION_SIZE), ACTION_SIZE, V_D_INDEX)

    def insert(buffer, k):
        o, a = jax.random.split(k)
        return lean_buffer.insert(
            buffer,
            next_obs=jax.random.normal(o, (1, OBSERVATION_SIZE)),
            action=jax.random.uniform(a, (1, ACTION_SIZE), minval=-1, maxval=1),
            reward=jnp.ones(1),
            terminated=jnp.zeros(1, bool),
            first=jnp.zeros(1, bool),
            valid=jnp.ones(1, bool),
        ), None

    keys = jax.random.split(jax.random.fold_in(obs_key, 1), BUFFER_ROWS)
    return jax.lax.scan(insert, buffer, keys)[0]


def time_updates(runs: int, precision: str, args: argparse.Namespace) -> dict:
    """One (runs, precision) cell: compile seconds, median seconds per update, TFLOP/s."""
    cfg = validate(TrainConfig(policy="structured", matmul_precision=precision))
    config = cfg.td3
    keys = jax.random.split(jax.random.PRNGKey(runs), runs)
    agents = jax.jit(jax.vmap(lambda k: td3.init(k, OBSERVATION_SIZE, ACTION_SIZE, config)))(keys)
    buffers = jax.jit(jax.vmap(filled_buffer))(keys)
    update_keys = jax.vmap(jax.random.split, in_axes=(0, None))(keys, args.updates)
    flags = jnp.arange(args.updates) % config.policy_delay == config.policy_delay - 1
    updates = at_network_precision(
        cfg,
        jax.vmap(lambda a, b, k: td3_updates(a, b, k, flags, config)),
    )
    start = time.perf_counter()
    compiled = jax.jit(updates).lower(agents, buffers, update_keys).compile()
    compile_s = time.perf_counter() - start
    one = at_network_precision(cfg, jax.vmap(lambda a, b, k: td3_update(a, b, k, True, config)))
    cost = jax.jit(one).lower(agents, buffers, update_keys[:, 0]).compile().cost_analysis()
    cost = cost[0] if isinstance(cost, list) else cost
    jax.block_until_ready(compiled(agents, buffers, update_keys))
    times = []
    for _ in range(args.repeats):
        start = time.perf_counter()
        jax.block_until_ready(compiled(agents, buffers, update_keys))
        times.append((time.perf_counter() - start) / args.updates)
    median = statistics.median(times)
    flops = float((cost or {}).get("flops", float("nan")))
    return {
        "runs": runs,
        "precision": precision,
        "compile_s": compile_s,
        "update_s": median,
        "update_s_repeats": times,
        "update_flops_with_actor_step": flops,
        "tflops_per_s": flops / median / 1e12,
    }


def main(argv: Sequence[str] | None = None) -> None:
    args = parse_args(argv)
    exit_unless_path_kind("--out", args.out, "file")
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    rows = []
    for runs in args.runs:
        for precision in args.precisions:
            rows.append(time_updates(runs, precision, args))
            r = rows[-1]
            print(f"{runs} runs, {precision}: {1e3 * r['update_s']:.3f} ms", flush=True)
            out.write_text(json.dumps({"device": jax.devices()[0].device_kind, "rows": rows}))
    print(f"device: {jax.devices()[0].device_kind}; full results in {out}")
    print("| runs | " + " | ".join(f"{p} ms (TFLOP/s)" for p in args.precisions) + " |")
    print("|---" * (1 + len(args.precisions)) + "|")
    for runs in args.runs:
        cells = [r for r in rows if r["runs"] == runs]
        text = [f"{1e3 * r['update_s']:.3f} ({r['tflops_per_s']:.1f})" for r in cells]
        print(f"| {runs} | " + " | ".join(text) + " |")
    base = {r["runs"]: r["update_s"] for r in rows if r["precision"] == args.precisions[0]}
    for r in rows:
        r["speedup_over_first"] = base[r["runs"]] / r["update_s"]
    out.write_text(json.dumps({"device": jax.devices()[0].device_kind, "rows": rows}))


if __name__ == "__main__":
    main()
