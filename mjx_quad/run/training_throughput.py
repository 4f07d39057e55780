"""Training throughput versus the number of vmapped runs, with the profile that bounds it.

For each algorithm and width it builds the real training program (`make_train`, one chunk =
`--chunk-steps` env steps per run and a noise-free evaluation), compiles
`jax.jit(jax.vmap(run_chunk, in_axes=(0, None)))` (the chunk index shared) ahead of time, runs
it once as a warm-up and then `--repeats` times, each call consuming the previous state
(donated, as in a real run) and given its chunk's index, with `block_until_ready` before every
clock read. Reported per width: env steps/s and gradient updates/s summed over runs, compile
time, TD3's device instructions per env iteration of the compiled chunk
(`kernels_per_iteration`: at small widths on a GPU each costs about a kernel launch),
replay-buffer bytes per run, peak device memory, and the measured speed-up over running the same
runs one after another (N x the time of one run, both measured in this invocation on this
device). `--random-steps 0` builds TD3's program without its random-phase gate (a `lax.cond` on
the chunk index; the trainer drops it when there is no random phase), so that the gate's cost
can be read against the default `--random-steps 1`; `--skip-profile` times the chunk alone.

- TD3 (`--td3-policy`: direct, structured (the default) or residual): widths = `--seeds` runs
  of `--td3-envs` envs each.
- One-step DDPG (highly structured): `--ddpg-seeds` runs x `--ddpg-envs` parallel episodes.

The profile splits a chunk into its parts, each timed alone at the same width: one batched env
step, one fused TD3 (or DDPG) update vmapped over the runs, and one evaluation. `predicted_s` is
what those parts add up to; it shows whether
the sequential updates, the env or the evaluation bound the loop. `update_flops` is XLA's own
count of floating-point operations in one vmapped TD3 update (all runs, the actor step counted
on every `policy_delay`-th), so `update_tflops_per_s` says how close the updates run to the
card's peak; `update_bytes` is XLA's count of the bytes the update reads and writes (weights,
gradients, Adam's moments, the target networks, the sampled batch), so `update_gbytes_per_s`
says how close they run to its memory bandwidth. `update_counter_s` is the same updates with the
actor step computed on every update (what a per-run step counter costs under vmap): the
baseline of the shared actor-step flags.
`extrapolated_3e5_s` is the median chunk time scaled to 3e5 env steps per run (one evaluation
per chunk, so slightly more evaluations than the paper's protocol): the wall time a full-length
program of this width would take, estimated, not run.

Widths run in the order given, so a long sweep can put the width that matters right after the
width-1 baseline (`--seeds 1,1024,64,256`); the speed-up needs width 1 to come first.

    python benchmarks/train_throughput.py                       # small default on a CPU
    python benchmarks/train_throughput.py --seeds 1,8,64,256,1024 --ddpg-envs 1,10,100,1000 \
        --buffer-size 1000000  # the DDPG buffer holds 1000 episodes: one per env

Full results go to `--out` (JSON, rewritten after each measurement); a table is printed last.
"""

import argparse
import dataclasses
import gc
import statistics
import time
from collections.abc import Sequence

import jax
import jax.numpy as jnp
import numpy as np

from mjx_quad.errors import exit_bad_input, exit_unless_path_kind
from mjx_quad.learn.algorithms import algorithm_spec
from mjx_quad.learn.config import NETWORK_PRECISIONS, TrainConfig
from mjx_quad.learn.make_train import (
    TD3Schedule,
    Training,
    make_train,
    seed_keys,
    updates_per_iteration,
)
from mjx_quad.run import step_parts
from mjx_quad.run.chunk_profile import profile
from mjx_quad.run.compilation_cache import follow_environment
from mjx_quad.run.measuring import (
    add_physics_arguments,
    comma_list,
    environment_info,
    error_record,
    log,
    physics_config,
    write_json,
)
from mjx_quad.run.sharding import compile_chunk, devices_used, sharded_programs
from mjx_quad.run.validation import exit_unless_valid, updates_problem

PROTOCOL_STEPS = 300_000  # env steps per run of the paper's protocol
TD3_POLICIES = algorithm_spec("td3").policies


def parse_args(argv: Sequence[str] | None = None) -> argparse.Namespace:
    """Flags; the defaults are a CPU-sized run."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--algorithms", default="td3,ddpg", help="comma list of td3, ddpg")
    p.add_argument("--seeds", default="1,4", help="TD3 widths (vmapped runs)")
    p.add_argument("--td3-envs", type=int, default=1, help="parallel envs per TD3 run")
    p.add_argument("--td3-policy", default="structured", help=", ".join(TD3_POLICIES))
    p.add_argument("--ddpg-seeds", type=int, default=1, help="one-step DDPG runs")
    p.add_argument("--ddpg-envs", default="1,10", help="parallel episodes per DDPG run")
    p.add_argument("--chunk-steps", type=int, default=500, help="env steps per run per chunk")
    p.add_argument("--episode-steps", type=int, default=1000, help="control steps per episode")
    p.add_argument(
        "--updates-per-step",
        type=float,
        default=1.0,
        help="updates per env step (TD3) or finished episode (DDPG); x envs must be whole",
    )
    p.add_argument("--buffer-size", type=int, default=300_000, help="replay capacity per run")
    p.add_argument("--buffer-dtype", default="float32", help="float32 or bfloat16")
    p.add_argument(
        "--matmul-precision",
        default=TrainConfig.matmul_precision,
        choices=tuple(NETWORK_PRECISIONS),
        help="the networks' matmul precision (matmul_precision)",
    )
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument(
        "--random-steps",
        type=int,
        default=1,
        help="TD3's random phase: 1 keeps its gate in the program, as in training; 0 drops it",
    )
    p.add_argument("--skip-profile", action="store_true", help="time the chunk only")
    add_physics_arguments(p)
    p.add_argument("--max-seconds", type=float, default=1e9, help="skip widths after this")
    p.add_argument("--out", default="results/train_throughput.json")
    args = p.parse_args(argv)
    args.algorithms = comma_list("--algorithms", args.algorithms, ("td3", "ddpg"))
    args.seeds = comma_list("--seeds", args.seeds)
    args.ddpg_envs = comma_list("--ddpg-envs", args.ddpg_envs)
    return args


def train_config(args: argparse.Namespace, policy: str, seeds: int, num_envs: int) -> TrainConfig:
    """A training run whose chunk is `--chunk-steps` env steps, learning from its first step.
    With the default `--random-steps 1` only the first action is random, and the program keeps
    the random-phase check that training's 10 000 random steps need. Validated as the command
    line validates: a bad value exits 2 with its sentence."""
    physics = physics_config(args)
    base = TrainConfig()
    # A TD3 iteration is one step of every env; a one-step DDPG round is an episode of every env.
    # The DDPG chunk holds at least the env steps of a whole round, so each chunk runs one round
    # or more (a chunk whose target an earlier round overshot would run none).
    per_iteration = num_envs if policy != "highly_structured" else num_envs * args.episode_steps
    chunk = max(args.chunk_steps, per_iteration) // per_iteration * per_iteration
    cfg = dataclasses.replace(
        base,
        policy=policy,
        seeds=seeds,
        num_envs=num_envs,
        eval_every=chunk,
        total_steps=chunk * (args.repeats + 2),
        random_steps=args.random_steps,
        updates_per_step=args.updates_per_step,
        buffer_size=args.buffer_size,
        buffer_dtype=args.buffer_dtype,
        matmul_precision=args.matmul_precision,
        task=dataclasses.replace(base.task, episode_steps=args.episode_steps),
        physics=physics,
        progress=False,
    )
    return exit_unless_valid(cfg)


def sweep_widths(args: argparse.Namespace) -> list[tuple[str, int, int]]:
    """(algorithm, seeds, num_envs) of every width of the sweep, in order."""
    plans = []
    if "td3" in args.algorithms:
        plans += [("td3", s, args.td3_envs) for s in args.seeds]
    if "ddpg" in args.algorithms:
        plans += [("ddpg", args.ddpg_seeds, n) for n in args.ddpg_envs]
    return plans


def width_policy(args: argparse.Namespace, algorithm: str) -> str:
    """The policy a width of `algorithm` trains."""
    return args.td3_policy if algorithm == "td3" else "highly_structured"


def device_memory() -> dict:
    """Bytes in use and the peak so far on the first device (empty where not reported)."""
    stats = jax.devices()[0].memory_stats() or {}
    return {k: stats[k] for k in ("bytes_in_use", "peak_bytes_in_use") if k in stats}


def tree_bytes(tree) -> int:
    """Bytes of every array leaf of a pytree."""
    return sum(x.size * x.dtype.itemsize for x in jax.tree.leaves(tree))


def counters(training: Training, state) -> np.ndarray:
    """(env steps, updates) done so far, summed over runs. TD3 counts its own updates; one-step
    DDPG does round(updates_per_step * num_envs) updates (K critic + K actor steps each) per
    round of num_envs episodes."""
    progress_steps, episodes = jax.device_get((state.progress.env_steps, state.progress.episodes))
    cfg = training.config
    if cfg.algorithm == "td3":
        updates = jax.device_get(state.agent.steps).sum()
    else:
        updates = episodes.sum() // cfg.num_envs * updates_per_iteration(cfg)
    return np.array([progress_steps.sum(), updates], np.int64)


def rounds_per_run(training: Training, updates: float, seeds: int) -> float | None:
    """One-step DDPG's rounds of episodes per run that `updates` (summed over runs, as
    `counters` counts them) took; a chunk runs rounds until its env-step target is met, more of
    them when episodes end early. None for TD3."""
    cfg = training.config
    if cfg.algorithm == "td3":
        return None
    return float(updates) / updates_per_iteration(cfg) / seeds


def width_label(algorithm: str, seeds: int, num_envs: int) -> str:
    """How the progress lines name one width of the sweep."""
    return f"{algorithm} seeds={seeds} envs={num_envs}"


def iteration_kernels(training: Training, compiled_text: str) -> int | None:
    """`step_parts.kernels` of one TD3 env iteration in the compiled chunk's loop; None for
    one-step DDPG (episode loops of unknown length) or where XLA unrolled the loop."""
    if training.config.algorithm != "td3":
        return None
    iterations = TD3Schedule.from_config(training.config).iterations  # then the evaluation
    try:
        return sum(step_parts.kernels(compiled_text, iterations).values())
    except ValueError:
        return None


def time_chunks(training: Training, seeds: int, repeats: int, label: str) -> dict:
    """Compile the vmapped chunk, warm up, then time `repeats` chained calls (state donated)."""
    keys = seed_keys(training.config)
    init, chunk, shardings = sharded_programs(training, keys)
    state = jax.block_until_ready(init(keys))
    start = time.perf_counter()
    compiled = compile_chunk(chunk, state)
    compile_s = time.perf_counter() - start
    kernels = iteration_kernels(training, compiled.as_text())
    # progress lines, so that a run cut off by a time limit shows which stage it reached
    log(f"{label}: compiled in {compile_s:.1f} s; warm-up chunk")
    before = counters(training, state)
    start = time.perf_counter()
    state = jax.block_until_ready(compiled(state, np.int32(0)))
    warmup_s = time.perf_counter() - start
    rounds = rounds_per_run(training, (counters(training, state) - before)[1], seeds)
    in_rounds = "" if rounds is None else f" ({rounds:.3g} rounds of episodes per run)"
    log(f"{label}: warm-up chunk {warmup_s:.1f} s{in_rounds}; timing {repeats}")
    times, done = [], []
    for i in range(1, repeats + 1):
        before = counters(training, state)
        start = time.perf_counter()
        state = jax.block_until_ready(compiled(state, np.int32(i)))
        times.append(time.perf_counter() - start)
        done.append((counters(training, state) - before).tolist())
    median = statistics.median(times)
    env_steps, updates = (statistics.median(d[k] for d in done) for k in range(2))
    return {
        "compile_s": compile_s,
        "kernels_per_iteration": kernels,
        "warmup_s": warmup_s,
        "warmup_rounds_per_run": rounds,
        "rounds_per_run_per_chunk": rounds_per_run(training, updates, seeds),
        "repeats_s": times,
        "median_s": median,
        "env_steps_per_chunk": env_steps,
        "env_steps_per_s": env_steps / median,
        "updates_per_s": updates / median,
        "buffer_bytes_per_run": tree_bytes(state.buffer) // seeds,
        "state_bytes_per_run": tree_bytes(state) // seeds,
        "finite": bool(jnp.all(jnp.isfinite(state.progress.best_return))),
        "memory": device_memory(),
        "devices": devices_used(shardings),
        "state": state,
    }


def measure(args, algorithm: str, seeds: int, num_envs: int, single: dict | None) -> dict:
    """One width: the timed chunk, its profile and the speed-up over one run at a time."""
    policy = width_policy(args, algorithm)
    cfg = train_config(args, policy, seeds, num_envs)
    training = make_train(cfg)
    record = {"algorithm": algorithm, "policy": policy, "seeds": seeds, "num_envs": num_envs}
    timed = time_chunks(training, seeds, args.repeats, width_label(algorithm, seeds, num_envs))
    state = timed.pop("state")
    record |= timed
    if not args.skip_profile:
        parts = record["profile"] = profile(training, state, args.repeats)
        if algorithm == "td3":
            iterations = cfg.eval_every // num_envs
            record["predicted_s"] = (
                iterations * (parts["env_step_s"] + updates_per_iteration(cfg) * parts["update_s"])
                + parts["evaluation_s"]
            )
    steps_per_run = timed["env_steps_per_chunk"] / seeds
    record["extrapolated_3e5_s"] = timed["median_s"] * PROTOCOL_STEPS / steps_per_run
    if single is not None:
        one_by_one = (
            single["median_s"] / single["env_steps_per_chunk"] * timed["env_steps_per_chunk"]
        )
        record["speedup_vs_one_by_one"] = one_by_one / timed["median_s"]
    del state
    gc.collect()
    return record


def run(args: argparse.Namespace) -> dict:
    """Every width of every algorithm; results rewritten to JSON after each."""
    results = {"config": vars(args), "environment": environment_info(), "records": []}
    started = time.perf_counter()
    plans = sweep_widths(args)
    singles: dict[str, dict] = {}
    for algorithm, seeds, num_envs in plans:
        label = width_label(algorithm, seeds, num_envs)
        if time.perf_counter() - started > args.max_seconds:
            log(f"{label}: skipped, --max-seconds reached")
            continue
        try:
            record = measure(args, algorithm, seeds, num_envs, singles.get(algorithm))
        except Exception as err:  # an OOM ends this algorithm's sweep, not the benchmark
            record = {"algorithm": algorithm, "seeds": seeds, "num_envs": num_envs}
            record |= error_record(err)
            log(f"{label}: FAILED {record['error'][:200]}")
            results["records"].append(record)
            write_json(results, args.out)
            if record["oom"]:
                plans = [p for p in plans if p[0] != algorithm]
            continue
        if algorithm == "td3" and seeds == 1 or algorithm == "ddpg" and algorithm not in singles:
            singles.setdefault(algorithm, record)
            record.setdefault("speedup_vs_one_by_one", 1.0)  # the baseline itself
        results["records"].append(record)
        write_json(results, args.out)
        log(
            f"{label}: {record['env_steps_per_s']:.4g} env steps/s, "
            f"compile {record['compile_s']:.1f} s, profile {record.get('profile')}"
        )
    results["wall_s"] = time.perf_counter() - started
    write_json(results, args.out)
    return results


def markdown_table(results: dict) -> str:
    """The short table printed last."""
    device = results["environment"]["device"]["device_kind"]
    lines = [
        f"device: {device}",
        "| algorithm | runs | envs/run | env steps/s | updates/s | × one by one | compile s "
        "| env step ms | update ms (counter) | update TFLOP/s | update GB/s | eval s "
        "| chunk s (predicted) | 3e5 steps s (extrapolated) | buffer MB/run | peak GB |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in results["records"]:
        if "error" in r:
            lines.append(
                f"| {r['algorithm']} | {r['seeds']} | {r['num_envs']} | {r['error'][:60]} |"
            )
            continue
        nan = float("nan")
        p = r.get("profile") or dict(
            env_step_s=nan,
            update_s=nan,
            update_tflops_per_s=nan,
            update_gbytes_per_s=nan,
            evaluation_s=nan,
        )
        peak = r["memory"].get("peak_bytes_in_use")
        peak_gb = peak / 1e9 if peak else float("nan")
        predicted = f" ({r['predicted_s']:.3g})" if "predicted_s" in r else ""
        # no baseline in this sweep (TD3 without width 1): no ratio, rather than a made-up 1
        speedup = f"{r['speedup_vs_one_by_one']:.3g}" if "speedup_vs_one_by_one" in r else "—"
        counter = f" ({1e3 * p['update_counter_s']:.3g})" if "update_counter_s" in p else ""
        lines.append(
            f"| {r['algorithm']} | {r['seeds']} | {r['num_envs']} | {r['env_steps_per_s']:.4g} "
            f"| {r['updates_per_s']:.4g} | {speedup} "
            f"| {r['compile_s']:.1f} | {1e3 * p['env_step_s']:.3g} | {1e3 * p['update_s']:.3g}"
            f"{counter} "
            f"| {p['update_tflops_per_s']:.3g} | {p['update_gbytes_per_s']:.3g} "
            f"| {p['evaluation_s']:.3g} "
            f"| {r['median_s']:.3g}{predicted} | {r['extrapolated_3e5_s']:.4g} "
            f"| {r['buffer_bytes_per_run'] / 1e6:.3g} | {peak_gb:.3g} |"
        )
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> None:
    """Run the sweep and print the table."""
    args = parse_args(argv)
    exit_unless_path_kind("--out", args.out, "file")
    follow_environment()
    if args.td3_policy not in TD3_POLICIES:
        exit_bad_input(
            f"--td3-policy must be one of {', '.join(TD3_POLICIES)}, not {args.td3_policy!r}"
        )
    widths = [("--td3-envs", args.td3_envs)] if "td3" in args.algorithms else []
    if "ddpg" in args.algorithms:
        widths += [("--ddpg-envs", n) for n in args.ddpg_envs]
    for flag, num_envs in widths:
        problem = updates_problem(args.updates_per_step, num_envs, ("--updates-per-step", flag))
        if problem is not None:
            exit_bad_input(problem)
    for algorithm, seeds, num_envs in sweep_widths(args):  # every width's config, before any runs
        train_config(args, width_policy(args, algorithm), seeds, num_envs)
    results = run(args)
    print(markdown_table(results))
