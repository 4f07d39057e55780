"""Compile time of the Table II programs, and what the XLA flags and JAX's cache do to it.

Builds each policy's program exactly as `benchmarks/rise_steps.py` does (its flags are accepted
here too), then times: building the runs' initial state (its own small program), lowering and
compiling the training chunk, and `--chunks` chunks run after it, so a flag that shortens
compile but slows the kernels shows up in the same JSON. TD3's chunks in the random phase skip
their updates (the first 2 at the Table II settings), so they run first and are timed apart
(`random_phase_chunk_s`): `chunk_s` holds chunks that update at every step. Run one
process per setting; XLA's flags (`XLA_FLAGS`) and JAX's persistent cache
(`JAX_COMPILATION_CACHE_DIR`) are read when the process starts, and the output records both:

    python benchmarks/compile_time.py --policies direct --seeds 5 --physics-dt 0.005 --substeps 2
    JAX_COMPILATION_CACHE_DIR=/tmp/jaxcache python benchmarks/compile_time.py ...   # twice
    XLA_FLAGS=--xla_gpu_autotune_level=0 python benchmarks/compile_time.py ...

`--compare-lowering` also lowers each chunk from the sharded state itself, as the training code
did before `sharding.shapes_only`, and checks that both give the same program and results.
"""

import argparse
import json
import os
import re
import time
from collections import Counter
from collections.abc import Sequence
from pathlib import Path

import jax
import numpy as np

from mjx_quad.analysis import study
from mjx_quad.errors import exit_bad_input, exit_unless_path_kind
from mjx_quad.run import run_folder
from mjx_quad.run.compilation_cache import follow_environment
from mjx_quad.run.sharding import CHUNK_INDEX, shapes_only, sharded_programs


def parse_args(argv: Sequence[str] | None = None) -> argparse.Namespace:
    """rise_steps' flags (they describe the programs) and this script's own."""
    p = argparse.ArgumentParser(
        description=__doc__.splitlines()[0],
        parents=[study.parser(add_help=False)],
        conflict_handler="resolve",  # --out is a JSON file here
    )
    p.add_argument("--chunks", type=int, default=2, help="chunks run and timed after compile")
    p.add_argument("--label", default="", help="a name for this setting in the table")
    p.add_argument(
        "--compare-lowering",
        action="store_true",
        help="also lower from the sharded state itself and check that the program is the same",
    )
    p.add_argument("--out", default="results/compile_time.json", help="JSON output")
    args = study.resolve_defaults(p.parse_args(argv))
    study.check_args(args)
    problems = [
        (args.chunks < 1, "--chunks must be at least 1"),
        (
            bool(args.replot),
            "--replot belongs to rise_steps.py: this script only compiles and times",
        ),
    ]
    for bad, message in problems:
        if bad:
            exit_bad_input(message)
    return args


def time_policy(args: argparse.Namespace, policy: str) -> dict:
    """Seconds to build the initial state, lower and compile the chunk (from shapes, as
    `sharding.compile_chunk` does, but timed apart), run the random-phase chunks, and run
    `--chunks` chunks after them."""
    training, keys, flags = study.policy_program(args, policy)
    start = time.perf_counter()
    init, chunk, _ = sharded_programs(training, keys)
    state = jax.block_until_ready(init(keys, *flags))
    init_s = time.perf_counter() - start
    start = time.perf_counter()
    lowered = chunk.lower(shapes_only(state), CHUNK_INDEX)
    lower_s = time.perf_counter() - start
    start = time.perf_counter()
    compiled = lowered.compile()
    compile_s = time.perf_counter() - start
    random_phase = min(training.updating_from_chunk, training.num_chunks)
    chunk_s = []
    for i in range(min(random_phase + args.chunks, training.num_chunks)):
        start = time.perf_counter()
        state = jax.block_until_ready(compiled(state, np.int32(i)))
        chunk_s.append(time.perf_counter() - start)
    recorded = run_folder.recorded_evaluations(jax.device_get(state.progress))
    returns = np.asarray(jax.device_get(state.progress.eval_returns[:, :recorded]))
    row = {
        "policy": policy,
        "runs": int(keys.shape[0]),
        "init_s": init_s,
        "lower_s": lower_s,
        "compile_s": compile_s,
        "random_phase_chunk_s": chunk_s[:random_phase],
        "chunk_s": chunk_s[random_phase:],
        "evaluations_recorded": recorded,
        "eval_returns_finite": bool(np.isfinite(returns).all()) if recorded else None,
    }
    if args.compare_lowering:
        row["from_sharded_state"] = compare_lowering(chunk, compiled, lambda: init(keys, *flags))
    return row


def _op_counts(compiled) -> Counter:
    """(result type, opcode) of every HLO instruction: names aside, what the program computes."""
    return Counter(re.findall(r"= (\S+) ([a-z\-]+)\(", compiled.as_text()))


def compare_lowering(chunk, compiled, fresh_state) -> dict:
    """Lower `chunk` again from a sharded state itself (second, so JAX's trace caches favour it)
    and compare with `compiled` (lowered from shapes only): HLO instructions, shardings, and the
    state after one chunk from the same start, bit for bit."""
    state = fresh_state()
    start = time.perf_counter()
    lowered = chunk.lower(state, np.int32(0))
    lower_s = time.perf_counter() - start
    other = lowered.compile()
    after = jax.device_get(other(state, np.int32(0)))
    ours = jax.device_get(compiled(fresh_state(), np.int32(0)))
    same = jax.tree.map(lambda a, b: np.array_equal(a, b, equal_nan=True), ours, after)
    ops = _op_counts(compiled)
    return {
        "lower_s": lower_s,
        "hlo_instructions": sum(ops.values()),
        "same_instructions": ops == _op_counts(other),
        "same_shardings": compiled.input_shardings == other.input_shardings
        and compiled.output_shardings == other.output_shardings,
        "same_state_after_one_chunk": bool(all(jax.tree.leaves(same))),
    }


def main(argv: Sequence[str] | None = None) -> None:
    """Time each policy's program; print a table, write JSON."""
    args = parse_args(argv)
    exit_unless_path_kind("--out", args.out, "file")
    follow_environment()
    setting = {
        "label": args.label,
        "XLA_FLAGS": os.environ.get("XLA_FLAGS", ""),
        "compilation_cache_dir": jax.config.jax_compilation_cache_dir,
    }
    rows = []
    for policy in args.policies.split(","):
        rows.append(time_policy(args, policy))
        r = rows[-1]
        chunks = ", ".join(f"{c:.2f}" for c in r["chunk_s"]) or "none past the random phase,"
        random = ", ".join(f"{c:.2f}" for c in r["random_phase_chunk_s"])
        print(
            f"{policy}: init {r['init_s']:.1f} s, lower {r['lower_s']:.1f} s, "
            f"compile {r['compile_s']:.1f} s, chunks {chunks} s"
            + (f" (random phase before them: {random} s)" if random else ""),
            flush=True,
        )
    out = {
        "device": str(jax.devices()[0].device_kind),
        "backend": jax.default_backend(),
        "jax": jax.__version__,
        "setting": setting,
        "args": vars(args),
        "policies": rows,
    }
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(out, indent=1))
    name = args.label or setting["XLA_FLAGS"] or "default"
    print(f"device: {out['device']}; setting: {name}; cache: {setting['compilation_cache_dir']}")
    print(
        "| policy | runs | init s | lower s | compile s | chunk s (median, past the random phase) |"
    )
    print("|---|---|---|---|---|---|")
    for r in rows:
        median = (
            np.median(r["chunk_s"]) if r["chunk_s"] else float("nan")
        )  # all in the random phase
        print(
            f"| {r['policy']} | {r['runs']} | {r['init_s']:.1f} | {r['lower_s']:.1f} | "
            f"{r['compile_s']:.1f} | {median:.2f} |"
        )
    for r in rows:
        if "from_sharded_state" in r:
            c = r["from_sharded_state"]
            print(
                f"{r['policy']}: lowered from the sharded state {c['lower_s']:.1f} s "
                f"(from shapes {r['lower_s']:.1f} s); same {c['hlo_instructions']} instructions: "
                f"{c['same_instructions']}, same shardings: {c['same_shardings']}, "
                f"same state after a chunk: {c['same_state_after_one_chunk']}"
            )
