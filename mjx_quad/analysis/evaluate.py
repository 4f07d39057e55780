"""The paper's evaluation of trained policies (docs/MODEL.md §8): disturbance test and gait orbits.

Disturbance test (Fig. 4): 20 s with early stop off; v_d = 2 m/s, 4 m/s from 4 s, 3 m/s from
8 s; a +10 N push at 12 s and a -10 N pull at 16 s along x on the torso, each held 1 s. Every
number is a field of `DisturbanceConfig`; `bodies="all"` writes the force to every body, as the
authors' code did (9 x 10 N in effect). Gait orbits (Fig. 5): 10 s at a constant 2 m/s; the
first `settle_seconds` are dropped before hip-vs-knee orbits and the periodicity score.

Metrics per seed, from the disturbance run: std of pitch and of torso height; cost of transport
COT = P_mean / (m g v_mean) with P = sum_j |tau_j qd_j| (and the positive-work-only variant);
mean |v - v_d| in each segment between schedule changes; falls (|pitch| > 1 rad or height < 0.3 m
at any step). From the gait run: the periodicity score of `gait_metrics.periodicity_score`, per leg
and its mean over legs.

Both rollouts are one jitted `lax.scan`, vmapped over the seeds' stacked actor parameters.

    python -m mjx_quad.analysis.evaluate runs/<run>   # writes runs/<run>/evaluation.json + PNGs
"""

import argparse
import dataclasses
import functools
import json
import sys
from collections.abc import Callable, Sequence
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

from mjx_quad.analysis import rollout_plots
from mjx_quad.errors import ConfigError, error_line
from mjx_quad.learn.acting import policy_function
from mjx_quad.run.run_folder import load_best_actors, read_config
from mjx_quad.sim import gait_metrics, robot
from mjx_quad.sim.env import EnvConfig, ForceSchedule, QuadrupedEnv, TaskSettings, VelocitySchedule

Policy = Callable[[dict, jnp.ndarray], jnp.ndarray]  # (actor params, actor input) -> action


@dataclasses.dataclass(frozen=True)
class DisturbanceConfig:
    """The disturbance test and the constant-speed gait run."""

    seconds: float = 20.0  # length of the disturbance run
    velocity_times: tuple[float, ...] = (0.0, 4.0, 8.0)  # s: when each desired speed starts
    velocity_values: tuple[float, ...] = (2.0, 4.0, 3.0)  # m/s
    force_times: tuple[float, ...] = (12.0, 16.0)  # s: when each push starts
    force_values: tuple[float, ...] = (10.0, -10.0)  # N along +x (forward push, backward pull)
    force_seconds: float = 1.0  # how long each push is held
    bodies: str = "torso"  # "torso", or "all" (every body, as the authors' code did)
    gait_velocity: float = 2.0  # m/s: the constant speed of the orbit run (Fig. 5)
    gait_seconds: float = 10.0  # length of the orbit run
    settle_seconds: float = 2.0  # start of the orbit run left out of orbits and periodicity

    def segments(self) -> list[tuple[float, float]]:
        """(start, end) of the intervals between schedule changes (speed or force)."""
        cuts = set(self.velocity_times) | {0.0, self.seconds}
        for t in self.force_times:
            cuts |= {t, t + self.force_seconds}
        cuts = sorted(c for c in cuts if 0.0 <= c <= self.seconds)
        return list(zip(cuts[:-1], cuts[1:], strict=True))


def force_schedule(env: QuadrupedEnv, config: DisturbanceConfig) -> ForceSchedule:
    """The pushes of the test on the configured bodies."""
    if config.bodies == "torso":
        mask = np.zeros(env.nbody, np.float32)
        mask[env.torso_id] = 1.0
    elif config.bodies == "all":
        mask = np.ones(env.nbody, np.float32)
        mask[0] = 0.0  # the world body
    else:
        raise ValueError(f"bodies must be 'torso' or 'all', not {config.bodies!r}")
    n = len(config.force_times)
    force = np.zeros((n, 3), np.float32)
    force[:, 0] = config.force_values
    return ForceSchedule(
        start=jnp.asarray(config.force_times, jnp.float32),
        duration=jnp.full(n, config.force_seconds, jnp.float32),
        force=jnp.asarray(force),
        body_mask=jnp.asarray(np.tile(mask, (n, 1))),
    )


def rollout(
    env: QuadrupedEnv,
    policy: Policy,
    params: dict,
    velocity: VelocitySchedule,
    forces: ForceSchedule,
    num_steps: int,
    settings: TaskSettings | None = None,
) -> dict:
    """One run with early stop off (and the env's `settings`, default its config's); per control
    step: time, speeds, pitch, height, power, falls, non-finite steps, joints and the x force on
    each body."""
    start = env.reset(
        jax.random.PRNGKey(0), velocity=velocity, forces=forces, early_stop=False, settings=settings
    )

    def body(state, _):
        state = env.step(state, policy(params, env.actor_input(state.obs)))
        m = state.metrics
        record = {
            "time": state.steps * env.control_dt,
            "forward_velocity": m["forward_velocity"],
            "desired_velocity": m["desired_velocity"],
            "pitch": state.data.qpos[robot.ROOT_PITCH],
            "height": state.data.qpos[robot.ROOT_Z],
            "power": m["power"],
            "positive_power": m["positive_power"],
            "fallen": m["fallen"],
            "nonfinite": m["nonfinite"],  # the physics went non-finite and was rolled back
            "joints": state.data.qpos[robot.LEG_JOINTS],
            "force_x": state.data.xfrc_applied[:, 0],  # (nbody,) N along x handed to MuJoCo
        }
        return state, record

    return jax.lax.scan(body, start, None, num_steps)[1]


def run_tests(env_config: EnvConfig, policy: Policy, stacked_params: dict, config=None) -> dict:
    """Disturbance and gait runs of every seed's actor; host arrays with a leading seed axis."""
    return run_test_variants(env_config, policy, stacked_params, [config or DisturbanceConfig()])[0]


def run_test_variants(
    env_config: EnvConfig,
    policy: Policy,
    stacked_params: dict,
    configs: Sequence,
    settings: TaskSettings | None = None,
) -> list[dict]:
    """`run_tests` for several configs of the same lengths, compiled once (schedules traced).

    `settings`, if given, holds each actor's env settings (a leading seed axis, as the actors):
    actors trained with other structured boxes or damping are tested in one program, each on
    its own controller and physics (a damping mix needs `physics.mixed_damping`)."""
    env = QuadrupedEnv(dataclasses.replace(env_config, early_stop=False))
    if settings is None:
        seeds = jax.tree.leaves(stacked_params)[0].shape[0]
        settings = jax.tree.map(lambda x: jnp.stack([x] * seeds), env.default_settings())

    def steps(seconds: float) -> int:
        return round(seconds / env.control_dt)

    @functools.partial(jax.jit, static_argnums=(5, 6))
    def both(params, settings, schedule, forces, gait_velocity, num_steps, gait_steps):
        constant = VelocitySchedule.constant(gait_velocity)
        still = ForceSchedule.none(env.nbody)

        def one(p, s):
            disturbed = rollout(env, policy, p, schedule, forces, num_steps, s)
            return disturbed, rollout(env, policy, p, constant, still, gait_steps, s)

        return jax.vmap(one)(params, settings)

    results = []
    for config in configs:
        schedule = VelocitySchedule(
            jnp.asarray(config.velocity_times, jnp.float32),
            jnp.asarray(config.velocity_values, jnp.float32),
        )
        forces = force_schedule(env, config)
        lengths = (steps(config.seconds), steps(config.gait_seconds))
        out = both(stacked_params, settings, schedule, forces, config.gait_velocity, *lengths)
        disturbed, gait = jax.device_get(out)
        results.append({"disturbance": disturbed, "gait": gait, "mass": env.total_mass})
    return results


def summarize(runs: dict, config=None) -> dict:
    """Table II's metrics per seed, and their mean and std over seeds."""
    config = config or DisturbanceConfig()
    d, g, mass = runs["disturbance"], runs["gait"], runs["mass"]
    seeds = d["pitch"].shape[0]
    per_seed = []
    for i in range(seeds):
        row = gait_metrics.stability(d["pitch"][i], d["height"][i])
        row["cot"] = gait_metrics.cost_of_transport(d["power"][i], mass, d["forward_velocity"][i])
        row["cot_positive_work"] = gait_metrics.cost_of_transport(
            d["positive_power"][i], mass, d["forward_velocity"][i]
        )
        row["fell"] = bool(np.any(d["fallen"][i] > 0))
        error = np.abs(d["forward_velocity"][i] - d["desired_velocity"][i])
        row["velocity_error"] = [
            float(np.mean(error[(d["time"][i] > a) & (d["time"][i] <= b)]))
            for a, b in config.segments()
        ]
        keep = g["time"][i] > config.settle_seconds
        joints = g["joints"][i][keep]
        legs = [
            gait_metrics.periodicity_score(joints[:, 2 * k], joints[:, 2 * k + 1]) for k in range(4)
        ]
        row["periodicity_per_leg"] = legs
        row["periodicity"] = float(np.nanmean(legs)) if np.any(np.isfinite(legs)) else None
        row["gait_fell"] = bool(np.any(g["fallen"][i] > 0))
        per_seed.append(row)
    summary = {"seeds": seeds, "segments": config.segments(), "per_seed": per_seed}
    for key in ("std_pitch", "std_height", "cot", "cot_positive_work", "periodicity"):
        values = np.array([np.nan if r[key] is None else r[key] for r in per_seed], float)
        with np.errstate(invalid="ignore"):  # an infinite COT makes the std NaN: reported None
            summary[key] = {"mean": _finite(np.nanmean(values)), "std": _finite(np.nanstd(values))}
    summary["falls"] = int(sum(r["fell"] for r in per_seed))
    errors = np.array([r["velocity_error"] for r in per_seed])
    summary["velocity_error_mean"] = errors.mean(axis=0).tolist()
    return summary


def _show(x: float | None) -> str:
    # None: not finite for some seed (COT is infinite when a run does not move forward)
    return "n/a" if x is None else f"{x:.3g}"


def _finite(x) -> float | None:
    return float(x) if np.isfinite(x) else None


def evaluate_run(run_dir: str | Path, config=None) -> tuple[dict, dict]:
    """Run both tests on every seed's best policy of a run folder: (runs, summary)."""
    cfg = read_config(run_dir)
    runs = run_tests(cfg.env, policy_function(cfg), load_best_actors(run_dir), config)
    return runs, summarize(runs, config)


def main(argv: Sequence[str] | None = None) -> int:
    """`python -m mjx_quad.analysis.evaluate RUN_DIR [--bodies all]`: evaluation.json and two
    PNGs."""
    parser = argparse.ArgumentParser(description="Disturbance test and gait orbits of a run.")
    parser.add_argument("run_dir")
    parser.add_argument("--bodies", default="torso", choices=("torso", "all"))
    parser.add_argument("--force", type=float, default=10.0, help="N of the push and the pull")
    args = parser.parse_args(argv)
    config = DisturbanceConfig(bodies=args.bodies, force_values=(args.force, -args.force))
    try:
        policy = read_config(args.run_dir).policy
        runs, summary = evaluate_run(args.run_dir, config)
    except ConfigError as err:
        print(error_line(err), file=sys.stderr)
        return 2
    run_dir = Path(args.run_dir)
    (run_dir / "evaluation.json").write_text(json.dumps(summary, indent=2))
    rollout_plots.disturbance_tracking(
        {policy: runs["disturbance"]}, config, run_dir / "disturbance.png"
    )
    rollout_plots.joint_orbits({policy: runs["gait"]}, config, run_dir / "orbits.png")
    show = lambda key: _show(summary[key]["mean"])  # noqa: E731
    print(
        f"{policy}: std pitch {show('std_pitch')} rad, std height {show('std_height')} m, "
        f"COT {show('cot')}, falls {summary['falls']}/{summary['seeds']}, "
        f"periodicity {show('periodicity')} -> {run_dir / 'evaluation.json'}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
