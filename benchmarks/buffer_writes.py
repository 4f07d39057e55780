"""Cost of one replay-buffer write inside a vmapped `scan`, by storage dtype.

Why the lean buffer keeps bfloat16 as uint16 bits: on a backend without native bf16 arithmetic
(XLA's CPU) a write into a bf16 array widens the array to f32 and back, so a buffer carried
through the training scan is copied whole at every step. This times, per step of a scan over
`--steps` writes, vmapped over `--runs` buffers of `--capacity` rows × `--width` columns: a raw
`dynamic_update_slice` into float32, bfloat16 and uint16 arrays, and `lean_buffer.insert` with
bfloat16 storage. Compile is excluded; each program is warmed up, then timed `--repeats` times
(median, blocking on the result).

    python benchmarks/buffer_writes.py                                 # 8 runs x 3e5 rows
    python benchmarks/buffer_writes.py --runs 1024 --capacity 300000   # on a GPU

Full results go to `--out` (JSON); a table is printed last.
"""

import argparse
import statistics
import time
from collections.abc import Callable, Sequence

import jax
import jax.numpy as jnp

from mjx_quad.errors import exit_unless_path_kind
from mjx_quad.learn.agents import lean_buffer
from mjx_quad.run.compilation_cache import follow_environment
from mjx_quad.run.measuring import environment_info, write_json


def parse_args(argv: Sequence[str] | None = None) -> argparse.Namespace:
    """Flags; the defaults are TD3's 3e5-slot buffer at 8 runs."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--runs", type=int, default=8, help="vmapped buffers")
    p.add_argument("--capacity", type=int, default=300_000, help="rows per buffer")
    p.add_argument("--width", type=int, default=40, help="floats per row (an observation)")
    p.add_argument("--steps", type=int, default=100, help="writes per timed scan")
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--out", default="results/buffer_writes.json")
    return p.parse_args(argv)


def time_scan(step: Callable, carry, steps: int, repeats: int) -> float:
    """Median seconds per step of a jitted, donated, vmapped scan of `step` over `carry`."""

    def chunk(c):
        return jax.lax.scan(lambda c, i: (step(c, i), None), c, jnp.arange(steps))[0]

    compiled = jax.jit(jax.vmap(chunk), donate_argnums=0).lower(carry).compile()
    carry = jax.block_until_ready(compiled(carry))
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        carry = jax.block_until_ready(compiled(carry))
        times.append(time.perf_counter() - start)
    return statistics.median(times) / steps


def raw_write(dtype) -> Callable:
    """One row written at the step's slot with `dynamic_update_slice`."""

    def step(buffer, i):
        row = jnp.ones((1, buffer.shape[-1]), dtype)
        return jax.lax.dynamic_update_slice(buffer, row, (i % buffer.shape[0], 0))

    return step


def lean_write(width: int) -> Callable:
    """One env step of one env written by `lean_buffer.insert`."""

    def step(buffer, i):
        return lean_buffer.insert(
            buffer,
            next_obs=jnp.full((1, width), i, jnp.float32),
            action=jnp.ones((1, 2)),
            reward=jnp.ones(1),
            terminated=jnp.zeros(1, bool),
            first=jnp.zeros(1, bool),
            valid=jnp.ones(1, bool),
        )

    return step


def run(args: argparse.Namespace) -> dict:
    """Every storage, timed at the same shape."""
    shape = (args.runs, args.capacity, args.width)
    results = {"config": vars(args), "environment": environment_info(), "records": []}
    for name, dtype in (
        ("float32", jnp.float32),
        ("bfloat16", jnp.bfloat16),
        ("uint16", jnp.uint16),
    ):
        seconds = time_scan(raw_write(dtype), jnp.zeros(shape, dtype), args.steps, args.repeats)
        results["records"].append({"write": f"raw {name}", "s_per_step": seconds})
    one = lean_buffer.init(args.capacity, 1, jnp.zeros(args.width), 2, 0, jnp.bfloat16)
    buffers = jax.tree.map(lambda x: jnp.broadcast_to(x, (args.runs, *x.shape)), one)
    seconds = time_scan(lean_write(args.width), buffers, args.steps, args.repeats)
    results["records"].append({"write": "lean_buffer.insert, bfloat16", "s_per_step": seconds})
    write_json(results, args.out)
    return results


def main(argv: Sequence[str] | None = None) -> None:
    args = parse_args(argv)
    exit_unless_path_kind("--out", args.out, "file")
    follow_environment()
    results = run(args)
    device = results["environment"]["device"]["device_kind"]
    print(f"device: {device}; {args.runs} runs x {args.capacity} rows x {args.width}")
    print("| write | ms per step |\n|---|---|")
    for r in results["records"]:
        print(f"| {r['write']} | {1e3 * r['s_per_step']:.3g} |")


if __name__ == "__main__":
    main()
