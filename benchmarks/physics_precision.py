"""Does the env step keep its physics at full float32 whatever the process's matmul default?

Rolls out the same episodes on the device JAX picks and records the torso and joint positions at
every control step: the hand-set trot (highly structured, 3 m/s) and the direct policy under a
fixed sequence of random torques. With `--reference` (this script's JSON from another run, e.g.
`JAX_PLATFORMS=cpu`) it prints how far the two trajectories are apart after 1, 10, 100, ...
control steps. `--physics-precision` overrides the env's own setting, to show what a lower one
costs (the env runs its physics at "highest" by itself, `env.PHYSICS_PRECISION`).

    JAX_PLATFORMS=cpu python benchmarks/physics_precision.py --out cpu.json
    python benchmarks/physics_precision.py --reference cpu.json --out gpu.json
    JAX_DEFAULT_MATMUL_PRECISION=highest python benchmarks/physics_precision.py --reference cpu.json
"""

import argparse
import json
import os
from collections.abc import Sequence
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

from mjx_quad.errors import exit_bad_input, exit_unless_path_kind
from mjx_quad.sim import env as env_module
from mjx_quad.sim.controllers import planner
from mjx_quad.sim.env import EnvConfig, QuadrupedEnv, VelocitySchedule

CHECKPOINTS = (1, 10, 100, 1000)  # control steps after which the gap is reported


def parse_args(argv: Sequence[str] | None = None) -> argparse.Namespace:
    """--steps, --out, --reference and --physics-precision."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--steps", type=int, default=1000, help="control steps per trajectory")
    p.add_argument("--out", default="results/physics_precision.json")
    p.add_argument("--reference", default="", help="this script's JSON of another run")
    p.add_argument(
        "--physics-precision",
        default=env_module.PHYSICS_PRECISION,
        choices=("highest", "tensorfloat32", "bfloat16"),
        help="override the env's physics precision (to measure what a lower one costs)",
    )
    args = p.parse_args(argv)
    if args.steps < 1:
        exit_bad_input(f"--steps must be at least 1, got {args.steps}")
    return args


def trajectories(steps: int) -> dict[str, np.ndarray]:
    """qpos (steps, 11) of the hand-set trot and of the direct policy under random torques."""
    trot = QuadrupedEnv(EnvConfig(policy="highly_structured", early_stop=False))
    direct = QuadrupedEnv(EnvConfig(policy="direct", early_stop=False))
    torques = jax.random.uniform(jax.random.PRNGKey(0), (steps, 8), minval=-0.3, maxval=0.3)

    def rollout(env, actions):
        start = env.reset(jax.random.PRNGKey(0), velocity=VelocitySchedule.constant(3.0))

        def body(state, action):
            state = env.step(state, action)
            return state, state.data.qpos

        return jax.lax.scan(body, start, actions)[1]

    trot_actions = jnp.broadcast_to(planner.reference_action(), (steps, 16))
    out = jax.jit(lambda: (rollout(trot, trot_actions), rollout(direct, torques)))()
    return dict(zip(("trot", "direct"), map(np.asarray, jax.device_get(out)), strict=True))


def gaps(ours: dict, reference: dict) -> dict[str, dict[int, float]]:
    """Largest |qpos difference| up to each checkpoint, per trajectory."""
    out = {}
    for name, qpos in ours.items():
        other = np.asarray(reference[name])
        n = min(len(qpos), len(other))
        difference = np.max(np.abs(qpos[:n] - other[:n]), axis=1)
        out[name] = {k: float(np.max(difference[:k])) for k in CHECKPOINTS if k <= n}
    return out


def main(argv: Sequence[str] | None = None) -> None:
    args = parse_args(argv)
    exit_unless_path_kind("--out", args.out, "file")
    env_module.PHYSICS_PRECISION = args.physics_precision
    qpos = trajectories(args.steps)
    result = {
        "device": jax.devices()[0].device_kind,
        "jax_default_matmul_precision": os.environ.get("JAX_DEFAULT_MATMUL_PRECISION"),
        "physics_precision": args.physics_precision,
        "qpos": {name: q.tolist() for name, q in qpos.items()},
    }
    if args.reference:
        reference = json.loads(Path(args.reference).read_text())
        result["reference"] = {"path": args.reference, "device": reference["device"]}
        result["gaps"] = gaps(qpos, reference["qpos"])
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(result))
    print(
        f"{result['device']}, JAX_DEFAULT_MATMUL_PRECISION="
        f"{result['jax_default_matmul_precision']}, physics at {args.physics_precision}; {out}"
    )
    if args.reference:
        print(f"largest |qpos gap| to {result['reference']['device']} within the first n steps")
        print("| trajectory | " + " | ".join(f"n = {k}" for k in result["gaps"]["trot"]) + " |")
        print("|---" * (1 + len(result["gaps"]["trot"])) + "|")
        for name, row in result["gaps"].items():
            print(f"| {name} | " + " | ".join(f"{v:.2e}" for v in row.values()) + " |")


if __name__ == "__main__":
    main()
