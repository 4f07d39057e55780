"""Where a control step's time goes: the physics step against the env's own XLA work around it
(`benchmarks/env_step_parts.py`).

For each policy and batch size B, three jitted scans of `--steps` steps of B envs, timed in one
process (compile separate, warm-up, median of `--repeats`):

1. physics: `physics.step` alone under vmap, ctrl held (the raw step of `throughput.py`);
2. env: `vmap(env.step)` with the policy's fixed action (`throughput.py`'s env rollout);
3. env without physics: the same env step with the physics step replaced by the identity, so
   that only the decoder, torque law, reward, end conditions and observation remain (XLA folds
   the roll-back's select between two equal states away: its cost is in env - physics only).

Beside the times, the kernels one batched step launches: the instructions of the compiled
scan's loop body that run on the device (fusions, library calls, copies; not parameters,
constants, tuples or bitcasts), with the loops inside it counted at their trip counts. On a
GPU at small batches each kernel costs about its launch latency, so (3)'s time over its kernel
count is what one launch costs, and the kernel count is what the env's share of the step is
made of.

    python benchmarks/env_step_parts.py --batch-sizes 1,256 --steps 100 --repeats 3
"""

import argparse
import re
from collections.abc import Sequence

import jax
import jax.numpy as jnp

from mjx_quad.errors import exit_bad_input, exit_unless_path_kind
from mjx_quad.run.measuring import (
    add_physics_arguments,
    comma_list,
    environment_info,
    fixed_action,
    log,
    physics_config,
    scan_steps,
    time_jitted,
    write_json,
)
from mjx_quad.sim.env import EnvConfig, QuadrupedEnv

POLICY_NAMES = ("direct", "structured", "highly_structured")
# HLO opcodes that launch nothing on the device
_NOT_KERNELS = {
    "parameter",
    "constant",
    "get-tuple-element",
    "tuple",
    "bitcast",
    "opt-barrier",
    "after-all",
    "add-dependency",
    "partition-id",
    "replica-id",
}
_OPCODE = re.compile(r"=\s*(?:\([^=]*?\)|\S+)\s+([a-z][a-z0-9\-]*)\(")
_HEADER = re.compile(r"^(ENTRY )?%(\S+) \(")
_BODY = re.compile(r"body=%([^,\s]+)")
_CALLED = re.compile(r"(?:to_apply|calls)=%([^,\s]+)")
_TRIPS = re.compile(r'"known_trip_count":\{"n":"(\d+)"')
_CONTROL_FLOW = re.compile(
    r"(?:body|condition|true_computation|false_computation)=(%[^,\s]+)"
    r"|branch_computations=\{([^}]*)\}"
)


class StillPhysics:
    """A physics whose step leaves the state as it is (every other attribute the real one's)."""

    def __init__(self, physics):
        self._physics = physics

    def step(self, data):
        """The identity: no physics."""
        return data

    def __getattr__(self, name):
        return getattr(self._physics, name)


def parse_args(argv: Sequence[str] | None = None) -> argparse.Namespace:
    """Flags; a bad value exits 2 with one sentence."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--batch-sizes", default="1,256", help="comma list of env batch sizes")
    p.add_argument("--steps", type=int, default=100, help="steps per timed scan")
    p.add_argument("--repeats", type=int, default=3, help="timed calls per program (median)")
    p.add_argument("--policies", default=",".join(POLICY_NAMES), help="comma list")
    add_physics_arguments(p)
    p.add_argument("--out", default="results/env_step_parts.json", help="JSON results file")
    args = p.parse_args(argv)
    args.batch_sizes = comma_list("--batch-sizes", args.batch_sizes)
    args.policies = comma_list("--policies", args.policies, POLICY_NAMES)
    if args.steps < 1 or args.repeats < 1:
        exit_bad_input("--steps and --repeats must be positive")
    exit_unless_path_kind("--out", args.out, "file")
    return args


def _computations(text: str) -> dict[str, list[str]]:
    """The instruction lines of each computation of an HLO module's text, by name ("ENTRY" too)."""
    blocks: dict[str, list[str]] = {}
    lines: list[str] = []
    for line in text.splitlines():
        header = _HEADER.match(line)
        if header:
            lines = blocks.setdefault("ENTRY" if header.group(1) else header.group(2), [])
        elif line.startswith("  "):
            lines.append(line)
    return blocks


def _count(blocks: dict[str, list[str]], name: str, counts: dict[str, int], times: int) -> None:
    """Add the device instructions of computation `name`, run `times` times, to `counts`; the
    loops and branches it calls are added too (a loop of unknown trip count counted once, every
    branch of a conditional counted)."""
    for line in blocks[name]:
        match = _OPCODE.search(line)
        if not match or match.group(1) in _NOT_KERNELS:
            continue
        if match.group(1) == "call":  # a computation run in place: its instructions count
            _count(blocks, _CALLED.search(line).group(1), counts, times)
            continue
        counts[match.group(1)] = counts.get(match.group(1), 0) + times
        trips = _TRIPS.search(line)
        inner = times * (int(trips.group(1)) if trips else 1)
        for called in _CONTROL_FLOW.finditer(line):
            for branch in (called.group(1) or called.group(2)).split(","):
                _count(blocks, branch.strip().lstrip("%"), counts, inner)


def _outer_loop(blocks: dict[str, list[str]], trips: int, name: str = "ENTRY") -> str | None:
    """The first loop instruction of `trips` trips in computation `name` or one it calls."""
    for line in blocks[name]:
        known = _TRIPS.search(line)
        if " while(" in line and known and int(known.group(1)) == trips:
            return line
        match = _OPCODE.search(line)
        called = _CALLED.search(line)
        if match and match.group(1) == "call" and called:
            found = _outer_loop(blocks, trips, called.group(1))
            if found:
                return found
    return None


def kernels(compiled_text: str, steps: int) -> dict[str, int]:
    """Device instructions per step of a compiled scan of `steps` steps (`measuring.scan_steps`), by
    opcode: those of the body of its loop, with the loops and branches inside it."""
    blocks = _computations(compiled_text)
    loop = _outer_loop(blocks, steps)
    if loop is None:  # XLA unrolls loops of very few trips
        raise ValueError(f"the compiled program holds no loop of {steps} trips to count")
    counts: dict[str, int] = {}
    _count(blocks, _BODY.search(loop).group(1), counts, 1)
    return counts


def measure(env: QuadrupedEnv, still: QuadrupedEnv, batch: int, args: argparse.Namespace) -> dict:
    """The three programs' times and kernel counts at one batch size (`still`: `env` with
    `StillPhysics`)."""
    state = jax.jit(jax.vmap(env.reset))(jax.random.split(jax.random.PRNGKey(0), batch))
    action = jnp.broadcast_to(fixed_action(env.config.policy), (batch, env.action_size))
    programs = {  # each (state or data, action) -> the same, batched
        "physics": (lambda data, _: jax.vmap(env.physics.step)(data), state.data),
        "env": (jax.vmap(env.step), state),
        "env_without_physics": (jax.vmap(still._step), state),
    }
    hlo: dict[str, str] = {}
    record = {}
    for name, (step, start) in programs.items():
        timing = time_jitted(
            scan_steps(step, args.steps),
            (start, action),
            args.repeats,
            on_compiled=lambda compiled, name=name: hlo.update({name: compiled.as_text()}),
        )
        counted = kernels(hlo[name], args.steps)
        record[name] = {
            "ms_per_step": 1e3 * timing.median_s / args.steps,
            "compile_s": timing.compile_s,
            "repeats_s": timing.repeats_s,
            "kernels": sum(counted.values()),
            "kernels_by_opcode": counted,
        }
    parts = record["env_without_physics"]
    parts["us_per_kernel"] = 1e3 * parts["ms_per_step"] / max(parts["kernels"], 1)
    record["env_over_physics_ms"] = record["env"]["ms_per_step"] - record["physics"]["ms_per_step"]
    return record


def table(results: dict) -> str:
    """The short table printed last."""
    lines = [
        "| policy | batch | physics ms (kernels) | env ms (kernels) "
        "| env without physics ms (kernels, us each) | env - physics ms |",
        "|---|---|---|---|---|---|",
    ]
    for policy, batches in results["policies"].items():
        for batch, r in batches.items():
            w = r["env_without_physics"]
            lines.append(
                f"| {policy} | {batch} | {r['physics']['ms_per_step']:.3f} "
                f"({r['physics']['kernels']}) | {r['env']['ms_per_step']:.3f} "
                f"({r['env']['kernels']}) | {w['ms_per_step']:.3f} ({w['kernels']}, "
                f"{w['us_per_kernel']:.1f}) | {r['env_over_physics_ms']:.3f} |"
            )
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> None:
    """Measure every policy at every batch size, write the JSON, print the table."""
    args = parse_args(argv)
    physics = physics_config(args)
    results = {"command": vars(args), "environment": environment_info(), "policies": {}}
    for policy in args.policies:
        env = QuadrupedEnv(EnvConfig(policy=policy, physics=physics))
        still = QuadrupedEnv(env.config)
        still.physics = StillPhysics(env.physics)
        results["policies"][policy] = {}
        for batch in args.batch_sizes:
            results["policies"][policy][str(batch)] = measure(env, still, batch, args)
            log(f"{policy} at {batch}: {results['policies'][policy][str(batch)]['env']}")
            write_json(results, args.out)
    print(table(results))
