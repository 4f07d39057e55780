"""What a training run writes and how it is read back.

A run folder holds: config.yaml (the resolved config), curves.json and curves.csv (per seed),
tb/ (TensorBoard scalars, written anew from the checkpoint on resume), best_policy/ (orbax
checkpoint of the best actor of every seed, stacked on a leading seed axis),
learning_curve.png and summary.json.
"""

import csv
import json
import math
import struct
from collections.abc import Sequence
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
import orbax.checkpoint as ocp
from tensorboardX.proto import event_pb2

from mjx_quad.errors import ConfigError, check_path_kind
from mjx_quad.learn.acting import policy_function
from mjx_quad.learn.config import TrainConfig
from mjx_quad.run import curve_plots
from mjx_quad.run import curves as curve_stats
from mjx_quad.run.cli_config import from_yaml, to_yaml
from mjx_quad.sim.env import EnvConfig, QuadrupedEnv

CONFIG_FILE = "config.yaml"
BEST_POLICY_DIR = "best_policy"


def _finite_or_none(values) -> list:
    return [None if not math.isfinite(v) else float(v) for v in np.asarray(values, float).ravel()]


def _per_output(values, names: Sequence[str], n: int) -> dict[str, list]:
    """{output name: per-seed lists of its first `n` per-evaluation values} of a (seeds,
    evaluations, outputs) array (NaN -> None)."""
    values = np.asarray(values, float)[:, :n]
    return {name: [_finite_or_none(s) for s in values[:, :, k]] for k, name in enumerate(names)}


def grid(cfg: TrainConfig) -> np.ndarray:
    """The nominal evaluation grid: eval_every, 2 eval_every, ..."""
    return cfg.eval_every * np.arange(1, cfg.num_evaluations + 1)


def write_config(run_dir: Path, cfg: TrainConfig) -> None:
    """Save the resolved config."""
    (run_dir / CONFIG_FILE).write_text(to_yaml(cfg))


def read_config(run_dir: str | Path) -> TrainConfig:
    """The config a run folder was trained with."""
    check_path_kind("", run_dir, "run folder")
    path = Path(run_dir) / CONFIG_FILE
    if not path.is_file():
        raise ConfigError(f"{path} not found: {run_dir} is not a run folder")
    return from_yaml(path.read_text())


def recorded_evaluations(progress) -> int:
    """Curve points recorded so far by the runs of a seed-stacked `Progress` (all runs alike)."""
    return int(np.max(np.asarray(progress.evaluations)))


def write_curves(run_dir: Path, cfg: TrainConfig, progress) -> dict:
    """curves.json and curves.csv from the (seed-stacked) `Progress`; returns the JSON dict.

    curves.json also holds, per actor output (by name), each evaluation's saturation and mean
    centred output; curves.csv keeps the scalar saturation only (a column per output would
    make it too wide)."""
    n = recorded_evaluations(progress)
    names = cfg.policy_spec.action_names
    eval_returns = np.asarray(progress.eval_returns)[:, :n]
    data = {
        "policy": cfg.policy,
        "early_stop": cfg.early_stop,
        "grid_steps": grid(cfg)[:n].tolist(),
        "eval_steps": np.asarray(progress.eval_steps)[:, :n].tolist(),
        "eval_returns": [_finite_or_none(r) for r in eval_returns],
        "train_returns": [_finite_or_none(r) for r in np.asarray(progress.train_returns)[:, :n]],
        "eval_saturation": [
            _finite_or_none(r) for r in np.asarray(progress.eval_saturation)[:, :n]
        ],
        "action_names": list(names),
        "eval_saturation_per_output": _per_output(progress.eval_saturation_per_output, names, n),
        "eval_mean_output": _per_output(progress.eval_mean_output, names, n),
        "best_return": _finite_or_none(progress.best_return),
        "env_steps": np.asarray(progress.env_steps).tolist(),
        "nonfinite_events": np.asarray(progress.nonfinite_events).tolist(),
    }
    (run_dir / "curves.json").write_text(json.dumps(data, indent=1))
    with open(run_dir / "curves.csv", "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(
            [
                "seed",
                "evaluation",
                "grid_steps",
                "env_steps",
                "eval_return",
                "train_return",
                "eval_saturation",
            ]
        )
        for seed in range(eval_returns.shape[0]):
            for i in range(n):
                writer.writerow(
                    [
                        seed,
                        i,
                        data["grid_steps"][i],
                        data["eval_steps"][seed][i],
                        data["eval_returns"][seed][i],
                        data["train_returns"][seed][i],
                        data["eval_saturation"][seed][i],
                    ]
                )
    return data


def write_tensorboard(
    writer, progress, evaluation: int, grid_step: int, action_names: Sequence[str]
) -> None:
    """One evaluation's scalars for every seed and their mean (per actor output, named by
    `action_names`: the means only); the best return is the highest up to that evaluation, so
    past evaluations can be written again from a later state."""
    history = np.asarray(progress.eval_returns)[:, : evaluation + 1]
    returns = history[:, -1]
    for seed, value in enumerate(returns):
        writer.add_scalar(f"eval_return/seed_{seed}", float(value), grid_step)
    writer.add_scalar("eval_return/mean", float(np.mean(returns)), grid_step)
    writer.add_scalar("best_return/mean", float(np.mean(np.max(history, axis=1))), grid_step)
    saturation = np.asarray(progress.eval_saturation)[:, evaluation]
    for seed, value in enumerate(saturation):
        writer.add_scalar(f"actor_saturation/seed_{seed}", float(value), grid_step)
    writer.add_scalar("actor_saturation/mean", float(np.mean(saturation)), grid_step)
    per_output = {
        "actor_saturation": np.asarray(progress.eval_saturation_per_output)[:, evaluation],
        "actor_mean_output": np.asarray(progress.eval_mean_output)[:, evaluation],
    }
    for tag, values in per_output.items():
        for name, mean in zip(action_names, np.mean(values, axis=0), strict=True):
            writer.add_scalar(f"{tag}/{name}", float(mean), grid_step)
    writer.flush()


def read_tensorboard(run_dir: str | Path) -> dict[str, list[tuple[int, float, float]]]:
    """tag -> (step, value, wall time) of every scalar in the run's tb/ event files, in the
    order written (event files are named by their start time)."""
    scalars = {}
    for path in sorted((Path(run_dir) / "tb").glob("events.out.tfevents.*")):
        data, offset = path.read_bytes(), 0
        while offset < len(data):  # TFRecord: length, its CRC, the event, the event's CRC
            (length,) = struct.unpack("<Q", data[offset : offset + 8])
            event = event_pb2.Event.FromString(data[offset + 12 : offset + 12 + length])
            offset += 12 + length + 4
            for value in event.summary.value:
                scalars.setdefault(value.tag, []).append(
                    (event.step, value.simple_value, event.wall_time)
                )
    return scalars


def save_best_policy(run_dir: Path, best_actor) -> None:
    """Checkpoint the best actor of every seed (leading seed axis)."""
    path = (run_dir / BEST_POLICY_DIR).resolve()
    with ocp.StandardCheckpointer() as checkpointer:
        checkpointer.save(path, {"actor": best_actor}, force=True)


def _final_per_output(per_output: dict[str, list]) -> dict[str, list]:
    """{output name: per seed, its value at the last evaluation (None without one)}."""
    return {name: [s[-1] if s else None for s in seeds] for name, seeds in per_output.items()}


def write_summary(run_dir: Path, cfg: TrainConfig, data: dict, timing: dict) -> dict:
    """summary.json: rise step, highest reward, per-seed best returns, the actors' saturation
    and timings."""
    returns = np.array([[np.nan if v is None else v for v in r] for r in data["eval_returns"]])
    steps = np.asarray(data["grid_steps"])
    summary = {
        "policy": cfg.policy,
        "early_stop": cfg.early_stop,
        "seeds": cfg.seeds,
        "env_steps": data["env_steps"],
        "rise_step": curve_stats.rise_step(steps, returns) if returns.size else None,
        "highest_reward": curve_stats.highest_reward(returns) if returns.size else None,
        "best_return_per_seed": data["best_return"],
        # the share of the actor's outputs with |pre-activation| > 3 at the last evaluation
        "final_saturation_per_seed": [s[-1] if s else None for s in data["eval_saturation"]],
        "saturated_seeds": curve_stats.saturated_seeds(data["eval_saturation"]),
        # per actor output at the last evaluation: that share, and the mean centred output
        "final_saturation_per_output": _final_per_output(data["eval_saturation_per_output"]),
        "final_mean_output": _final_per_output(data["eval_mean_output"]),
        "nonfinite_events": data["nonfinite_events"],
        **timing,
    }
    (run_dir / "summary.json").write_text(json.dumps(summary, indent=1))
    if returns.size:
        curve_plots.learning_curves(
            {cfg.policy: (steps, returns)},
            run_dir / "learning_curve.png",
            title=f"{cfg.policy}, early stop {'on' if cfg.early_stop else 'off'}",
        )
    return summary


def load_best_actors(run_dir: str | Path) -> dict:
    """The best actor parameters of every seed of a run, stacked on a leading seed axis."""
    path = (Path(run_dir) / BEST_POLICY_DIR).resolve()
    if not path.is_dir():
        raise ConfigError(f"{path} not found: the run saved no policy yet")
    with ocp.StandardCheckpointer() as checkpointer:
        return checkpointer.restore(path)["actor"]


def load_policy(run_dir: str | Path, seed: int = 0):
    """The best policy of one seed of a run as a jitted `obs -> action` function, `obs` the env's
    observation (26 values; 28 for the residual policy, whose last two are its gait clock).

    Also returns the env config it was trained on, so a rollout can rebuild the env:
    `act, env_config = load_policy("runs/x")`.
    """
    cfg = read_config(run_dir)
    stacked = load_best_actors(run_dir)
    num_seeds = jax.tree.leaves(stacked)[0].shape[0]
    if not 0 <= seed < num_seeds:
        raise ConfigError(f"seed {seed} is out of range: the run has {num_seeds} seeds")
    params = jax.tree.map(lambda x: jnp.asarray(x[seed]), stacked)
    env_config: EnvConfig = cfg.env
    env = QuadrupedEnv(env_config)
    policy = policy_function(cfg)

    @jax.jit
    def act(obs: jnp.ndarray) -> jnp.ndarray:
        return policy(params, env.actor_input(obs))

    return act, env_config
