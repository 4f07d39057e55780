"""Figures of the evaluation rollouts (matplotlib, PNG, no display needed): the disturbance test
(the paper's Fig. 4) and the joint orbits (Fig. 5)."""

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def disturbance_tracking(runs: dict, config, path: str | Path) -> Path:
    """Forward speed (mean +- std over seeds) under the disturbance test, one row per policy
    (the paper's Fig. 4); desired speed dashed, push and pull intervals shaded.

    `runs` maps a policy to its disturbance rollout (arrays with a leading seed axis).
    """
    fig, axes = plt.subplots(len(runs), 1, figsize=(8, 2.6 * len(runs)), dpi=120, sharex=True)
    for ax, (name, run) in zip(np.atleast_1d(axes), runs.items(), strict=True):
        t = np.asarray(run["time"])[0]
        v = np.asarray(run["forward_velocity"])
        mean, std = v.mean(axis=0), v.std(axis=0)
        ax.plot(t, mean, label=f"forward speed ({v.shape[0]} seeds)")
        ax.fill_between(t, mean - std, mean + std, alpha=0.3)
        ax.plot(t, np.asarray(run["desired_velocity"])[0], "k--", linewidth=1, label="desired")
        for start, force in zip(config.force_times, config.force_values, strict=True):
            color = "tab:green" if force > 0 else "tab:red"
            ax.axvspan(start, start + config.force_seconds, color=color, alpha=0.15)
        falls = int(np.sum(np.any(np.asarray(run["fallen"]) > 0, axis=1)))
        ax.set_title(f"{name}: {falls} of {v.shape[0]} seeds fell", fontsize=10)
        ax.set_ylabel("m/s")
        ax.grid(alpha=0.3)
        ax.legend(loc="upper left", fontsize=8)
    np.atleast_1d(axes)[-1].set_xlabel("time (s); green: +x push, red: -x pull")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return Path(path)


def joint_orbits(runs: dict, config, path: str | Path, seed: int = 0) -> Path:
    """Hip vs knee angle of each leg at constant speed, one row per policy (the paper's Fig. 5).

    `runs` maps a policy to its gait rollout; the first `config.settle_seconds` are left out.
    """
    legs = ("front left", "front right", "back left", "back right")
    fig, axes = plt.subplots(len(runs), 4, figsize=(12, 2.8 * len(runs)), dpi=120, squeeze=False)
    for row, (name, run) in zip(axes, runs.items(), strict=True):
        t = np.asarray(run["time"])[seed]
        joints = np.asarray(run["joints"])[seed][t > config.settle_seconds]
        for k, ax in enumerate(row):
            ax.plot(joints[:, 2 * k], joints[:, 2 * k + 1], linewidth=0.8)
            ax.set_title(f"{name}, {legs[k]}", fontsize=9)
            ax.set_xlabel("hip (rad)")
            ax.set_ylabel("knee (rad)")
            ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return Path(path)
