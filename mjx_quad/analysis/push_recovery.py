"""Push robustness sweep: how hard and how long a push each trained policy survives and recovers
from (the paper tests one +10 N push and one -10 N pull, each held 1 s).

Every run starts at rest with early stop off and a constant desired speed v_d; one push of
`magnitude` N along +x (forward) or -x (backward) acts on the torso (or every body) from
`push_start` for `duration` s. Each (direction, duration, magnitude) case runs for every seed,
and one unpushed baseline run per seed says whether the policy tracks v_d at all.

Survival: the run never meets the env's termination condition (`QuadrupedEnv` with early stop
on): no control step with `fallen` (|pitch| > `TaskConfig.max_pitch`, 1 rad, or torso height <
`TaskConfig.min_height`, 0.3 m; what `evaluate.summarize` reports as `fell`) and none with
non-finite physics (which the env rolls back), from reset to the end of the run.

Recovery time: the torso's forward speed swings by tens of percent within a stride (the
hand-set trot: 1.6-3.1 m/s at v_d = 2 m/s), so it is first averaged over a trailing window of
n = `smoothing_seconds` / dt control steps (steps k - n + 1 ... k; n >= 1). Step k is in band
when |mean speed - v_d| <= `tolerance` v_d. With t_k = (k + 1) dt the time after step k
and t_end = push_start + duration, the recovery time is t_r - t_end for the earliest t_r =
t_k >= t_end from which every step up to the end of the run is in band (a step without a full
window is not). 'Never recovered' is `inf`: no such step, or the run did not survive. The
baseline's t_end is `push_start`, so a finite baseline time says the policy tracks v_d unpushed.

Statistics over seeds (`seed_statistics`, percentile bootstrap, 95 %): the survival rate (mean
of 0/1) and the interquartile mean of the recovery times, a never-recovered seed counted at the
run's end (t_end to the end: a lower bound on its time, as rise steps count a seed that never
rose at the budget), so where `never_recovered` > 0 the IQM and its interval are lower bounds.
"""

import dataclasses
import functools
from pathlib import Path

import jax
import jax.numpy as jnp
import matplotlib
import numpy as np

from mjx_quad.analysis import evaluate, seed_statistics
from mjx_quad.sim.env import EnvConfig, ForceSchedule, QuadrupedEnv, VelocitySchedule

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

DIRECTIONS = {"forward": 1.0, "backward": -1.0}  # the sign of the push along x
MAX_MAGNITUDE = 1000.0  # N: about 7 body weights of the 14 kg robot; beyond is out of range
RECORDED = ("forward_velocity", "fallen", "nonfinite")  # what the sweep keeps of each rollout


@dataclasses.dataclass(frozen=True)
class PushSweepConfig:
    """The grid of pushes and the run each push interrupts."""

    magnitudes: tuple[float, ...] = tuple(float(m) for m in range(10, 101, 10))  # N
    durations: tuple[float, ...] = (0.1, 0.25, 0.5, 1.0)  # s each push is held
    directions: tuple[str, ...] = ("forward", "backward")  # +x push, -x pull
    push_start: float = 4.0  # s after reset (the trot has settled by then)
    seconds: float = 10.0  # length of every run
    velocity: float = 3.0  # m/s, v_d (the paper's test pushes at 3 m/s)
    tolerance: float = 0.1  # recovered: the averaged speed within this share of v_d
    smoothing_seconds: float = 0.5  # s: trailing window of the speed average (about two strides)
    bodies: str = "torso"  # "torso", or "all" as `evaluate.DisturbanceConfig.bodies`

    def grid_shape(self) -> tuple[int, int, int]:
        """(directions, durations, magnitudes): the shape of every per-case array."""
        return len(self.directions), len(self.durations), len(self.magnitudes)

    def cases(self) -> list[tuple[str, float, float]]:
        """(direction, duration, magnitude) of every case, in `grid_shape` order."""
        return [(a, d, m) for a in self.directions for d in self.durations for m in self.magnitudes]

    def push_ends(self) -> np.ndarray:
        """t_end of the baseline (push_start) and then of every case (push_start + duration)."""
        ends = [self.push_start + d for _, d, _ in self.cases()]
        return np.array([self.push_start, *ends])

    def problem(self) -> str | None:
        """Why this sweep cannot run (one sentence), or None."""
        checks = [
            (bool(self.magnitudes), "the sweep needs at least one magnitude"),
            (bool(self.durations), "the sweep needs at least one duration"),
            (bool(self.directions), "the sweep needs at least one direction"),
            (
                all(0 < m <= MAX_MAGNITUDE for m in self.magnitudes),
                f"push magnitudes must be in (0, {MAX_MAGNITUDE:g}] N, got {self.magnitudes}",
            ),
            (all(d > 0 for d in self.durations), "push durations must be positive"),
            (
                set(self.directions) <= set(DIRECTIONS),
                f"directions must be forward or backward, got {self.directions}",
            ),
            (self.push_start > 0, "the push must start after the reset (push_start > 0)"),
            (
                self.push_start + max(self.durations, default=0) + self.smoothing_seconds
                <= self.seconds,
                "the run must last at least push_start + the longest duration + the smoothing "
                "window, so that every push has an end to recover in",
            ),
            (self.velocity > 0, "the desired speed must be positive"),
            (0 < self.tolerance < 1, "the tolerance must be a share of v_d in (0, 1)"),
            (self.smoothing_seconds >= 0, "the smoothing window cannot be negative"),
            (self.bodies in ("torso", "all"), "bodies must be 'torso' or 'all'"),
        ]
        return next((message for ok, message in checks if not ok), None)


def case_forces(env: QuadrupedEnv, config: PushSweepConfig) -> ForceSchedule:
    """The baseline's zero force, then every case's push, stacked on a leading case axis."""
    one = functools.partial(evaluate.DisturbanceConfig, bodies=config.bodies)
    tests = [one(force_times=(config.push_start,), force_values=(0.0,), force_seconds=0.0)]
    tests += [
        one(force_times=(config.push_start,), force_values=(DIRECTIONS[a] * m,), force_seconds=d)
        for a, d, m in config.cases()
    ]
    schedules = [evaluate.force_schedule(env, test) for test in tests]
    return jax.tree.map(lambda *leaves: jnp.stack(leaves), *schedules)


def push_rollouts(
    env: QuadrupedEnv,
    policy: evaluate.Policy,
    stacked_params: dict,
    forces: ForceSchedule,
    velocity: jax.Array | float,
    num_steps: int,
) -> dict:
    """Every seed x every case (jittable; `env`, `policy` and `num_steps` static): `RECORDED`
    per control step, each (seeds, cases, num_steps)."""
    schedule = VelocitySchedule.constant(velocity)

    def one(params: dict, push: ForceSchedule) -> dict:
        record = evaluate.rollout(env, policy, params, schedule, push, num_steps)
        return {name: record[name] for name in RECORDED}

    every_case = jax.vmap(one, in_axes=(None, 0))
    return jax.vmap(every_case, in_axes=(0, None))(stacked_params, forces)


def run_sweep(
    env_config: EnvConfig, policy: evaluate.Policy, stacked_params: dict, config: PushSweepConfig
) -> dict:
    """The sweep's rollouts on the host, one compiled program: `push_rollouts`' arrays and
    `control_dt`. Case 0 is the baseline, then `config.cases()` in order."""
    if (problem := config.problem()) is not None:
        raise ValueError(problem)
    env = QuadrupedEnv(dataclasses.replace(env_config, early_stop=False))
    program = jax.jit(push_rollouts, static_argnums=(0, 1, 5))
    num_steps = round(config.seconds / env.control_dt)
    forces = case_forces(env, config)
    runs = program(env, policy, stacked_params, forces, config.velocity, num_steps)
    return jax.device_get(runs) | {"control_dt": env.control_dt}


def recovery_times(
    speed: np.ndarray,
    push_end: np.ndarray,
    control_dt: float,
    velocity: float,
    tolerance: float,
    smoothing_seconds: float,
) -> np.ndarray:
    """The recovery time (module docstring) of each run, `inf` where never, ignoring falls.

    `speed` is (..., steps) forward speed after each control step; `push_end` broadcasts
    against its leading axes."""
    speed = np.asarray(speed, float)
    steps = speed.shape[-1]
    window = max(1, round(smoothing_seconds / control_dt))
    sums = np.cumsum(speed, axis=-1)
    sums[..., window:] = sums[..., window:] - sums[..., :-window]
    in_band = np.abs(sums / window - velocity) <= tolerance * velocity
    in_band[..., : window - 1] = False  # no full window yet
    to_the_end = np.flip(np.logical_and.accumulate(np.flip(in_band, -1), axis=-1), -1)
    time = (np.arange(steps) + 1) * control_dt
    end = np.asarray(push_end, float)[..., None]
    ok = to_the_end & (time >= end - control_dt / 2)
    first = np.argmax(ok, axis=-1)
    return np.where(ok.any(axis=-1), np.round(time[first] - end[..., 0], 9), np.inf)


def outcomes(runs: dict, config: PushSweepConfig) -> dict:
    """Per seed and run: `survived` (bool) and `recovery_time` (s, inf: never), each
    (seeds, 1 + cases), the baseline first."""
    failed = (np.asarray(runs["fallen"]) > 0) | (np.asarray(runs["nonfinite"]) > 0)
    survived = ~failed.any(axis=-1)
    recovery = recovery_times(
        runs["forward_velocity"],
        config.push_ends(),
        runs["control_dt"],
        config.velocity,
        config.tolerance,
        config.smoothing_seconds,
    )
    return {"survived": survived, "recovery_time": np.where(survived, recovery, np.inf)}


def statistics(survived: np.ndarray, recovery_time: np.ndarray, horizon: np.ndarray) -> dict:
    """Over seeds (axis 0) for each case (axis 1): `survival` and `recovery_time` as (statistic,
    low, high) rows (cases, 3) and `never_recovered` counts (cases,). `horizon` (cases,) is the
    longest time each case can measure; a never-recovered seed counts there (a lower bound)."""
    survived = np.asarray(survived, float)
    recovery = np.asarray(recovery_time, float)
    counted = np.where(np.isfinite(recovery), recovery, np.asarray(horizon, float)[None])
    cases = range(survived.shape[1])
    return {
        "survival": np.array([seed_statistics.interval(survived[:, c], np.mean) for c in cases]),
        "recovery_time": np.array([seed_statistics.interval(counted[:, c]) for c in cases]),
        "never_recovered": np.sum(~np.isfinite(recovery), axis=0),
    }


def summarize(runs: dict, config: PushSweepConfig) -> dict:
    """Per-seed outcomes and their statistics, the baseline's apart. Case arrays are shaped
    `grid_shape()`, then (3,) for (statistic, low, high) or (seeds,) for per-seed values."""
    per_seed = outcomes(runs, config)
    horizon = config.seconds - config.push_ends()
    stats = statistics(per_seed["survived"], per_seed["recovery_time"], horizon)
    shape = config.grid_shape()
    cases = {name: value[1:].reshape(*shape, *value.shape[1:]) for name, value in stats.items()}
    for name, value in per_seed.items():
        cases[f"{name}_per_seed"] = value[:, 1:].T.reshape(*shape, value.shape[0])
    return {
        "seeds": per_seed["survived"].shape[0],
        "baseline": {name: value[:, 0] for name, value in per_seed.items()},
        "cases": cases,
        "horizon": horizon[1:].reshape(shape),
    }


def _draw(ax, config: PushSweepConfig, rows: np.ndarray, horizon: np.ndarray | None) -> None:
    """One line per duration of (statistic, low, high) rows (durations, magnitudes, 3); with a
    `horizon` (durations,), each duration's 'never recovered' level dotted."""
    for d, (duration, row) in enumerate(zip(config.durations, rows, strict=True)):
        (line,) = ax.plot(config.magnitudes, row[:, 0], marker="o", label=f"{duration:g} s")
        ax.fill_between(config.magnitudes, row[:, 1], row[:, 2], color=line.get_color(), alpha=0.2)
        if horizon is not None:
            ax.axhline(horizon[d], color=line.get_color(), linestyle=":", linewidth=1)
    ax.set_xlabel("push magnitude (N)")
    ax.grid(alpha=0.3)


def figure(summaries: dict, config: PushSweepConfig, path: str | Path) -> Path:
    """Survival rate and recovery-time IQM vs magnitude, one line per duration with its 95 %
    band over seeds: two rows per policy (survival, recovery), a column per direction.
    `summaries` maps a policy to its `summarize` output."""
    rows, columns = 2 * len(summaries), len(config.directions)
    fig, axes = plt.subplots(
        rows, columns, figsize=(5 * columns, 3.2 * rows), dpi=120, squeeze=False, sharex=True
    )
    for p, (policy, summary) in enumerate(summaries.items()):
        for a, direction in enumerate(config.directions):
            top, bottom = axes[2 * p, a], axes[2 * p + 1, a]
            _draw(top, config, summary["cases"]["survival"][a], None)
            top.set_ylim(-0.05, 1.05)
            top.set_ylabel("survival rate")
            _draw(bottom, config, summary["cases"]["recovery_time"][a], summary["horizon"][a, :, 0])
            bottom.set_ylim(0, 1.05 * float(np.max(summary["horizon"])))
            bottom.set_ylabel("recovery time IQM (s)")
            top.set_title(f"{policy}, {direction} ({summary['seeds']} seeds)", fontsize=10)
    axes[0, 0].legend(title="held", fontsize=8)
    fig.suptitle(
        f"pushes at {config.push_start:g} s, v_d {config.velocity:g} m/s, 95 % bands over seeds; "
        "never recovered counts at the run's end (dotted: a lower bound)",
        fontsize=10,
    )
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return Path(path)
