"""Is a training run bit-reproducible on this device, and what does making it so cost?

The training program (`make_train`, seed-vmapped as `mjx_quad.train` runs it) is compiled once.
Then `--repeats` times it starts from one fresh initial state, copied from the host, and runs
`--chunks` chained chunks of `--chunk-steps` env steps per run, each ending in its evaluation.
After every chunk each part of the state (agent, replay buffer, running envs, progress, ...) is
hashed. Repeats of one executable that hash alike are reproducible in this process; where they
differ, the first chunk and part that differ say where the difference enters. With the default
10 000 random steps and 5000 steps per chunk, chunk 1 holds no update (chunk 2 updates at its
last step only, chunk 3 throughout): a difference in chunk 1 comes from the physics, the buffer
writes or the evaluation, not from learning. The chunks are timed,
so that running the script twice, once with `XLA_FLAGS=--xla_gpu_deterministic_ops=true`, gives
both the answer and the cost of the flag. `--against` compares the hashes with another
invocation's JSON (same flags but `--repeats`): two processes, two compiles.

    python benchmarks/determinism.py --seeds 2 --num-envs 4 --chunk-steps 40 --random-steps 40
    python benchmarks/determinism.py --policy structured --seeds 2 --num-envs 20 --out a.json
    XLA_FLAGS=--xla_gpu_deterministic_ops=true python benchmarks/determinism.py ... --against a.json

Full results go to `--out` (JSON); a short table is printed last.
"""

import argparse
import dataclasses
import hashlib
import json
import statistics
import time
from collections.abc import Sequence
from pathlib import Path

import jax
import numpy as np

from mjx_quad.errors import exit_bad_input, exit_unless_path_kind
from mjx_quad.learn.config import TaskConfig, TrainConfig
from mjx_quad.learn.make_train import make_train, seed_keys
from mjx_quad.run import run_folder
from mjx_quad.run.compilation_cache import follow_environment
from mjx_quad.run.measuring import (
    add_physics_arguments,
    environment_info,
    log,
    physics_config,
    write_json,
)
from mjx_quad.run.sharding import compile_chunk, sharded_programs
from mjx_quad.run.validation import exit_unless_valid
from mjx_quad.sim.policies import POLICIES


def parse_args(argv: Sequence[str] | None = None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--policy", default="structured", help=", ".join(POLICIES))
    p.add_argument("--seeds", type=int, default=2, help="vmapped runs")
    p.add_argument("--num-envs", type=int, default=20, help="parallel envs per run")
    p.add_argument("--chunk-steps", type=int, default=5000, help="env steps per run per chunk")
    p.add_argument("--chunks", type=int, default=3, help="chained chunks per repeat")
    p.add_argument("--repeats", type=int, default=3, help="runs of the one executable")
    p.add_argument("--random-steps", type=int, default=TrainConfig.random_steps)
    p.add_argument("--episode-steps", type=int, default=TaskConfig.episode_steps)
    p.add_argument("--buffer-size", type=int, default=TrainConfig.buffer_size)
    add_physics_arguments(p)
    p.add_argument("--against", default="", help="another invocation's JSON to compare with")
    p.add_argument("--out", default="results/determinism.json")
    return p.parse_args(argv)


def train_config(args: argparse.Namespace) -> TrainConfig:
    """The run: `--chunks` chunks of `--chunk-steps`, one evaluation after each, validated as
    the command line validates (a bad value exits 2 with its sentence)."""
    return exit_unless_valid(
        TrainConfig(
            policy=args.policy,
            seeds=args.seeds,
            num_envs=args.num_envs,
            eval_every=args.chunk_steps,
            total_steps=args.chunk_steps * args.chunks,
            random_steps=args.random_steps,
            buffer_size=args.buffer_size,
            task=TaskConfig(episode_steps=args.episode_steps),
            physics=physics_config(args),
            progress=False,
        )
    )


def part_hashes(state) -> dict[str, str]:
    """A hash of the bytes of each top-level field of a TrainState (None fields left out)."""
    hashes = {}
    state = jax.device_get(state)  # one transfer for all the parts
    for field in dataclasses.fields(state):
        leaves = jax.tree.leaves(getattr(state, field.name))
        if not leaves:
            continue
        digest = hashlib.sha256()
        for leaf in leaves:
            array = np.asarray(leaf)
            digest.update(str((array.dtype, array.shape)).encode())
            digest.update(np.ascontiguousarray(array).tobytes())
        hashes[field.name] = digest.hexdigest()[:16]
    return hashes


def first_difference(a: list[dict[str, str]], b: list[dict[str, str]]) -> dict | None:
    """The first chunk (1-based) whose hashes differ between two repeats, and the parts that
    differ there; None if every chunk hashes alike."""
    for chunk, (x, y) in enumerate(zip(a, b, strict=True), start=1):
        parts = sorted(name for name in x.keys() | y.keys() if x.get(name) != y.get(name))
        if parts:
            return {"chunk": chunk, "parts": parts}
    return None


def run_repeats(args: argparse.Namespace) -> dict:
    """Compile once, then `--repeats` runs of `--chunks` chunks from one initial state."""
    cfg = train_config(args)
    training = make_train(cfg)
    keys = seed_keys(cfg)
    init, chunk, shardings = sharded_programs(training, keys)
    initial = jax.device_get(init(keys))
    start = time.perf_counter()
    compiled = compile_chunk(chunk, initial)  # lowered from shapes: the host copy serves
    compile_s = time.perf_counter() - start
    log(f"compiled in {compile_s:.1f} s")
    repeats = []
    for repeat in range(args.repeats):
        # a fresh device copy each time (the chunk donates it), in place before the clock starts
        state = jax.block_until_ready(jax.device_put(initial, shardings))
        hashes, times = [], []
        for i in range(args.chunks):
            start = time.perf_counter()
            state = jax.block_until_ready(compiled(state, np.int32(i)))
            times.append(time.perf_counter() - start)
            hashes.append(part_hashes(state))
        progress = jax.device_get(state.progress)
        recorded = run_folder.recorded_evaluations(progress)
        returns = np.asarray(progress.eval_returns)[:, :recorded].tolist()
        repeats.append({"chunk_s": times, "hashes": hashes, "eval_returns": returns})
        log(f"repeat {repeat + 1}: chunks {', '.join(f'{t:.2f}' for t in times)} s")
    differences = [first_difference(repeats[0]["hashes"], r["hashes"]) for r in repeats[1:]]
    # chunk k of every repeat does the same work (the first has no updates, say): median per k
    by_chunk = [statistics.median(r["chunk_s"][k] for r in repeats) for k in range(args.chunks)]
    return {
        "compile_s": compile_s,
        "repeats": repeats,
        "median_chunk_s": by_chunk,
        "identical": all(d is None for d in differences),
        "differences_from_repeat_1": differences,
    }


NOT_COMPARED = ("out", "against", "repeats")  # flags that may differ between compared runs


def load_against(path: str, args: argparse.Namespace) -> dict:
    """The other invocation's results; one sentence and exit 2 if they are not of the same run."""
    try:
        other = json.loads(Path(path).read_text())
        config, hashes, flags = other["config"], other["repeats"][0]["hashes"], xla_flags(other)
    except (OSError, ValueError, KeyError, IndexError, TypeError):
        exit_bad_input(f"--against {path} is not the JSON of a determinism.py run")
    mine = {k: v for k, v in vars(args).items() if k not in NOT_COMPARED}
    differing = sorted(k for k in mine if config.get(k) != mine[k])
    if differing:
        exit_bad_input(
            f"--against {path} ran with other flags ({', '.join(differing)}), "
            "so its hashes cannot be compared"
        )
    return {"path": path, "xla_flags": flags, "hashes": hashes}


def compare_with(results: dict, against: dict) -> dict:
    """The first difference between this invocation's first repeat and another's."""
    first = first_difference(results["repeats"][0]["hashes"], against["hashes"])
    return {"path": against["path"], "xla_flags": against["xla_flags"], "first": first}


def xla_flags(results: dict) -> str:
    """The XLA_FLAGS a run had, as `environment_info` recorded them ("" for none)."""
    return results["environment"]["host"]["XLA_FLAGS"] or ""


def markdown(results: dict) -> str:
    """The short table printed last."""
    lines = [
        f"device: {results['environment']['device']['device_kind']}, "
        f"XLA_FLAGS={xla_flags(results) or '(none)'}",
        "| compile s | median s of chunk 1, 2, ... | repeats alike | first difference from "
        "repeat 1 |",
        "|---|---|---|---|",
    ]
    firsts = [d for d in results["differences_from_repeat_1"] if d]
    first = f"chunk {firsts[0]['chunk']}: {', '.join(firsts[0]['parts'])}" if firsts else "—"
    lines.append(
        f"| {results['compile_s']:.1f} "
        f"| {', '.join(f'{t:.3g}' for t in results['median_chunk_s'])} "
        f"| {'yes' if results['identical'] else 'no'} | {first} |"
    )
    if "against" in results:
        against = results["against"]
        found = against["first"]
        where = "none" if found is None else f"chunk {found['chunk']}: {', '.join(found['parts'])}"
        lines.append(f"against {against['path']} (XLA_FLAGS={against['xla_flags']}): {where}")
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> dict:
    """Run the repeats, compare, print the table; return the results."""
    args = parse_args(argv)
    exit_unless_path_kind("--out", args.out, "file")
    follow_environment()
    for flag in ("seeds", "chunk_steps", "chunks", "repeats"):
        if getattr(args, flag) < 1:
            exit_bad_input(f"--{flag.replace('_', '-')} must be at least 1")
    against = load_against(args.against, args) if args.against else None
    results = {"config": vars(args), "environment": environment_info()}
    results |= run_repeats(args)
    if against is not None:
        results["against"] = compare_with(results, against)
    write_json(results, args.out)
    print(markdown(results))
    return results
