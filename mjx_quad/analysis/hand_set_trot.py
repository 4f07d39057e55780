"""Does the hand-set trot still run under these physics settings? (no learning involved)

The planner's reference action (`planner.reference_action()`) drives the highly structured
policy for 10 s at each desired speed, early stop off, all speeds in one vmapped program. For
each speed: the return scaled to 1000 control steps of 0.01 s (the paper's episode), the mean
forward speed, the control steps spent fallen (|pitch| > 1 rad or height < 0.3 m) and the
non-finite physics steps. A speed "runs" when the robot never falls, the physics stays finite and,
up to 4 m/s, the mean speed is within 25 % of v_d (one hand-set vector is too slow beyond: the
learned policies adapt their parameters to v_d); a setting is usable for learning when every speed
of 1, 1.5, ..., 5 m/s runs. docs/PERFORMANCE.md lists the settings tried.

    python benchmarks/trot_stability.py --solver-iterations 2 --ls-iterations 2
"""

import argparse
import dataclasses
import json
from collections.abc import Sequence
from pathlib import Path

import jax
import jax.numpy as jnp

from mjx_quad.errors import ModelError, exit_bad_input, exit_unless_path_kind
from mjx_quad.run.compilation_cache import follow_environment
from mjx_quad.run.measuring import add_physics_arguments, physics_config
from mjx_quad.sim import robot
from mjx_quad.sim.controllers import planner
from mjx_quad.sim.env import EnvConfig, QuadrupedEnv, VelocitySchedule

EPISODE_SECONDS = 10.0
SPEED_TOLERANCE = 0.25  # "runs": no fall, no fault, mean speed within 25 % of v_d ...
TRACKED_UP_TO = 4.0  # m/s: ... at the speeds up to this one
DEFAULT_SPEEDS = "1,1.5,2,2.5,3,3.5,4,4.5,5"


def parse_args(argv: Sequence[str] | None = None) -> argparse.Namespace:
    """Physics flags (`mjx_quad.run.measuring`), speeds and the output file."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_physics_arguments(p)
    p.add_argument("--speeds", type=str, default=DEFAULT_SPEEDS, help="comma list of v_d (m/s)")
    p.add_argument("--out", type=str, default="results/trot_stability.json")
    args = p.parse_args(argv)
    try:
        args.speeds = [float(v) for v in args.speeds.split(",") if v.strip()]
    except ValueError:
        exit_bad_input(f"--speeds must be a comma list of numbers, got {args.speeds!r}")
    if not args.speeds or min(args.speeds) <= 0:
        exit_bad_input("--speeds must list at least one positive speed")
    return args


def trot(physics: robot.PhysicsConfig, speeds: list[float]) -> list[dict]:
    """The hand-set trot at each speed; one record per speed."""
    env = QuadrupedEnv(EnvConfig(policy="highly_structured", early_stop=False, physics=physics))
    steps = round(EPISODE_SECONDS / env.control_dt)
    action = planner.reference_action()

    def rollout(v_d):
        state = env.reset(jax.random.key(0), velocity=VelocitySchedule.constant(v_d))

        def body(state, _):
            state = env.step(state, action)
            m = state.metrics
            return state, (state.reward, m["forward_velocity"], m["fallen"], state.nonfinite)

        reward, speed, fallen, nonfinite = jax.lax.scan(body, state, None, length=steps)[1]
        return jnp.sum(reward), jnp.mean(speed), jnp.sum(fallen), jnp.sum(nonfinite)

    out = jax.device_get(jax.jit(jax.vmap(rollout))(jnp.asarray(speeds, jnp.float32)))
    return [
        {
            "v_d": v,
            "return_per_1000_steps": float(out[0][i]) * 1000 / steps,
            "mean_speed": float(out[1][i]),
            "fallen_steps": int(out[2][i]),
            "nonfinite_steps": int(out[3][i]),
            "runs": bool(
                out[2][i] == 0
                and out[3][i] == 0
                and (v > TRACKED_UP_TO or abs(float(out[1][i]) - v) <= SPEED_TOLERANCE * v)
            ),
        }
        for i, v in enumerate(speeds)
    ]


def main(argv: Sequence[str] | None = None) -> None:
    args = parse_args(argv)
    exit_unless_path_kind("--out", args.out, "file")
    follow_environment()
    physics = physics_config(args)
    try:
        records = trot(physics, args.speeds)
    except ModelError as err:
        exit_bad_input(err)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    result = {"physics": dataclasses.asdict(physics), "device": str(jax.devices()[0])}
    every = all(r["runs"] for r in records)
    out.write_text(json.dumps(result | {"speeds": records, "every_speed_runs": every}, indent=2))
    print(
        f"physics {physics.physics_dt} s x {physics.substeps}, solver iterations "
        f"{physics.solver_iterations}, ls {physics.ls_iterations}, implicit damping "
        f"{physics.implicit_damping}; full results in {out}"
    )
    print(
        "| v_d (m/s) | return / 1000 steps | mean speed (m/s) | fallen steps | non-finite | runs |"
    )
    print("|---|---|---|---|---|---|")
    for r in records:
        print(
            f"| {r['v_d']:g} | {r['return_per_1000_steps']:.0f} | {r['mean_speed']:.2f} "
            f"| {r['fallen_steps']} | {r['nonfinite_steps']} | {'yes' if r['runs'] else 'no'} |"
        )
    print(f"every speed runs: {'yes' if every else 'no'}")
