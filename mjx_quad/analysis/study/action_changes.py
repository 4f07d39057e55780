"""Which planner parameter holds a gait up? A study's highly structured best actors, their actions
changed by name.

Reads a study folder (results.json and best_actors.npz; `benchmarks/gaits.py` writes one per gait)
of the highly structured policy, whose actor sees v_d alone: at a constant `--velocity` each
early-stop seed's action is one vector. Each change of `CHANGES` is applied to every seed's action,
and every (change, seed) pair runs `--seconds` at that v_d from rest, early stop off, in one
vmapped program. Per change: the seeds that fall, and the median over seeds of the mean forward
speed, of the std of pitch, of the action and of the planner's timing and gains. Writes
action_changes.json into the study folder (or `--out`).

    python benchmarks/planner_action_changes.py --study results/gaits/bound
"""

import argparse
import dataclasses
from collections.abc import Callable, Sequence
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

from mjx_quad.analysis import evaluate
from mjx_quad.analysis.study.push_study import read_study, trained_actors
from mjx_quad.errors import ConfigError, exit_bad_input, exit_unless_path_kind
from mjx_quad.learn.acting import policy_function
from mjx_quad.learn.config import TrainConfig
from mjx_quad.run.compilation_cache import follow_environment
from mjx_quad.run.measuring import write_json
from mjx_quad.sim.controllers import planner
from mjx_quad.sim.env import ForceSchedule, QuadrupedEnv, VelocitySchedule
from mjx_quad.sim.policies import HIGHLY_STRUCTURED_NAMES

POLICY = "highly_structured"
_INDEX = {name: i for i, name in enumerate(HIGHLY_STRUCTURED_NAMES)}
_K_T = _INDEX["k_T"]  # k_T = a + 0.1 (`planner.decode`)


def _top(*names: str) -> Callable[[jnp.ndarray], jnp.ndarray]:
    """The change that sets these actions to 1, the top of their range."""
    return lambda a: a.at[..., [_INDEX[n] for n in names]].set(1.0)


def _k_t_halved(a: jnp.ndarray) -> jnp.ndarray:
    return a.at[..., _K_T].set(jnp.maximum(0.5 * (a[..., _K_T] + 0.1) - 0.1, 0.0))


def _hand_set(a: jnp.ndarray) -> jnp.ndarray:
    n = planner.NUM_PARAMETERS  # a learned gait keeps its offsets
    return a.at[..., :n].set(jnp.broadcast_to(planner.reference_action(), a[..., :n].shape))


# name -> the change of a (..., action) array of planner actions in [0, 1] (`planner.decode`)
CHANGES: dict[str, Callable[[jnp.ndarray], jnp.ndarray]] = {
    "as learned": lambda a: a,
    "every gain at its top": _top("k_r", "k_theta", "b_r", "b_theta"),
    "both dampings at their top": _top("b_r", "b_theta"),
    "k_T halved": _k_t_halved,
    "k_T at its floor (0.1)": lambda a: a.at[..., _K_T].set(0.0),
    "the hand-set trot's action": _hand_set,
}


def parse_args(argv: Sequence[str] | None = None) -> argparse.Namespace:
    """The study folder, the speed and length of each run, the output file."""
    p = argparse.ArgumentParser(description=" ".join(__doc__.split("\n\n")[0].split()))
    p.add_argument("--study", required=True, help="a highly structured study's folder")
    p.add_argument("--velocity", type=float, default=3.0, help="constant v_d of every run (m/s)")
    p.add_argument("--seconds", type=float, default=10.0, help="length of each run (s)")
    p.add_argument("--out", default=None, help="JSON file (default: <study>/action_changes.json)")
    args = p.parse_args(argv)
    if not args.velocity > 0 or not args.seconds > 0:
        exit_bad_input("--velocity and --seconds must be positive")
    return args


def changed_actions(actions: jnp.ndarray) -> jnp.ndarray:
    """(changes, seeds, action) from the seeds' (seeds, action), in `CHANGES`' order."""
    return jnp.stack([change(actions) for change in CHANGES.values()])


def run_changes(cfg: TrainConfig, actors: dict, velocity: float, seconds: float) -> dict:
    """Every change on every seed's action at `velocity` (the actors of a `cfg` run): per change,
    the seeds that fall and the medians over seeds."""
    env = QuadrupedEnv(dataclasses.replace(cfg.env, early_stop=False))
    policy = policy_function(cfg)
    v_d = jnp.array([velocity], jnp.float32)
    actions = changed_actions(jax.vmap(lambda params: policy(params, v_d))(actors))
    steps = round(seconds / env.control_dt)
    hold = lambda action, actor_input: action  # noqa: E731  (the action is the "params")

    def one(action):
        speed = VelocitySchedule.constant(velocity)
        record = evaluate.rollout(env, hold, action, speed, ForceSchedule.none(env.nbody), steps)
        fell = jnp.any(record["fallen"] > 0) | jnp.any(record["nonfinite"] > 0)
        return fell, jnp.mean(record["forward_velocity"]), jnp.std(record["pitch"])

    fell, speed, pitch = jax.device_get(jax.jit(jax.vmap(jax.vmap(one)))(actions))
    planned = decoded_medians(actions, velocity)
    actions = np.asarray(actions)
    return {
        name: {
            "fallen_seeds": int(fell[i].sum()),
            "seeds": int(fell.shape[1]),
            "median_mean_speed": float(np.median(speed[i])),
            "median_std_pitch": float(np.median(pitch[i])),
            "fell_per_seed": fell[i].tolist(),
            "median_action": np.median(actions[i], axis=0).tolist(),
            "median_planner": {k: float(v[i]) for k, v in planned.items()},
        }
        for i, name in enumerate(CHANGES)
    }


def decoded_medians(actions: jnp.ndarray, velocity: float) -> dict[str, np.ndarray]:
    """Per change, the median over seeds of the planner's timing (s) and gains (SI) of
    (changes, seeds, action)."""
    n, v_d = planner.NUM_PARAMETERS, jnp.float32(velocity)
    params = jax.vmap(jax.vmap(lambda a: planner.decode(a[:n], v_d)))(actions)
    values = {"t_stance": params.t_stance, "t_swing": params.t_swing, "delta": params.delta}
    values |= {k: getattr(params.gains, k) for k in ("k_r", "k_theta", "b_r", "b_theta")}
    return {k: np.median(np.asarray(v), axis=1) for k, v in values.items()}


def main(argv: Sequence[str] | None = None) -> None:
    args = parse_args(argv)
    study = Path(args.study)
    out = Path(args.out) if args.out else study / "action_changes.json"
    exit_unless_path_kind("--out", out, "file")
    follow_environment()
    try:
        policies, actors = read_study(study)
        if POLICY not in policies:
            raise ConfigError(f"{study} holds no early-stop actors of the {POLICY} policy")
        cfg, _, params = trained_actors(policies[POLICY], actors.get(POLICY, {}), ["early_stop"])
        rows = run_changes(cfg, params, args.velocity, args.seconds)
    except ConfigError as err:
        exit_bad_input(err)
    gait = cfg.env.task.gait
    record = {"study": str(study), "gait": gait, "velocity": args.velocity, "seconds": args.seconds}
    write_json(record | {"device": str(jax.devices()[0]), "changes": rows}, out)
    print(f"{gait} at v_d = {args.velocity:g} m/s for {args.seconds:g} s; full results in {out}")
    print(
        "| change | fallen seeds | median mean speed (m/s) | median std of pitch (rad) "
        "| median T_st, T_sw (s) | median k_theta (N m/rad) |"
    )
    print("|---|---|---|---|---|---|")
    for name, r in rows.items():
        planned = r["median_planner"]
        print(
            f"| {name} | {r['fallen_seeds']}/{r['seeds']} | {r['median_mean_speed']:.2f} "
            f"| {r['median_std_pitch']:.3f} | {planned['t_stance']:.3f}, {planned['t_swing']:.3f} "
            f"| {planned['k_theta']:.0f} |"
        )
    learned = rows["as learned"]["median_action"][planner.NUM_PARAMETERS :]
    if learned:
        print(
            "median learned phase offsets (FR, BL, BR): " + ", ".join(f"{o:.2f}" for o in learned)
        )
