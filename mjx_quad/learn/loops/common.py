"""What both training loops share: the learning curve (`Progress`), the chunk contract
(`Training`), and recording a curve point."""

import dataclasses
from collections.abc import Callable
from typing import Any

import jax
import jax.numpy as jnp
from flax import struct

from mjx_quad.learn.config import TrainConfig
from mjx_quad.sim.env import QuadrupedEnv, TaskSettings
from mjx_quad.sim.rollout import (
    EpisodeResult,
    evaluate,
    mean_output,
    saturation,
    saturation_per_output,
)


@struct.dataclass
class Progress:
    """Counters and the learning curve of one run."""

    env_steps: jnp.ndarray  # int32, control steps summed over the run's envs
    episodes: jnp.ndarray  # int32, finished training episodes
    evaluations: jnp.ndarray  # int32, points written to the curve so far
    eval_steps: jnp.ndarray  # (num_evaluations,) env steps at each evaluation
    eval_returns: jnp.ndarray  # (num_evaluations,) mean noise-free return at each evaluation
    # (num_evaluations,) share of the actor's outputs with |pre-activation| > 3 on the states of
    # each evaluation (`rollout.saturation`): near 1, the actor's gradient has died
    eval_saturation: jnp.ndarray
    # (num_evaluations, action_size) per actor output, on the states of each evaluation: the
    # share with |pre-activation| > 3 (`rollout.saturation_per_output`) and the mean output
    # centred to [-1, 1] (`rollout.mean_output`; near ±1, collapsed onto one end of its range)
    eval_saturation_per_output: jnp.ndarray
    eval_mean_output: jnp.ndarray
    train_returns: jnp.ndarray  # (num_evaluations,) mean return of the training episodes
    best_return: jnp.ndarray  # highest mean evaluation return so far
    best_actor: dict  # actor parameters that achieved it
    nonfinite_events: jnp.ndarray  # int32, TD3 steps or DDPG episodes whose physics went non-finite


@dataclasses.dataclass(frozen=True)
class Training:
    """The pure functions of a run (see `mjx_quad.learn.make_train`)."""

    config: TrainConfig
    env: QuadrupedEnv
    # (key, early_stop=None, normalize_observations=None, settings: RunSettings = None) -> state
    init: Callable[..., Any]
    run_chunk: Callable[[Any, jax.Array | int], Any]  # (state, chunks run so far) -> state
    policy: Callable[[dict, jnp.ndarray], jnp.ndarray]  # (actor params, actor input) -> action
    # the first chunk every step of which updates (TD3's earlier ones are in the random phase)
    updating_from_chunk: int = 0

    @property
    def vmapped_chunk(self) -> Callable[[Any, jax.Array | int], Any]:
        """`run_chunk` over a batch of runs, with the chunk index they share left unbatched."""
        return jax.vmap(self.run_chunk, in_axes=(0, None))

    @property
    def num_chunks(self) -> int:
        """Chunks in a whole run: one per evaluation."""
        return self.config.num_evaluations

    def train(self, key: jax.Array, early_stop: jnp.ndarray | bool | None = None) -> Any:
        """The whole run: init, then every chunk in a scan.

        `early_stop` overrides the config's cost function and may be traced:
        `jax.vmap(training.train)(keys, flags)` trains both cost functions in one program.
        """
        state = self.init(key, early_stop)
        chunks = jnp.arange(self.num_chunks, dtype=jnp.int32)
        return jax.lax.scan(lambda s, i: (self.run_chunk(s, i), None), state, chunks)[0]


def updates_per_iteration(cfg: TrainConfig) -> int:
    """Updates after each vectorized step (TD3) or round of episodes (one-step DDPG)."""
    return max(1, round(cfg.updates_per_step * cfg.num_envs))


def new_progress(cfg: TrainConfig, actor_params: dict) -> Progress:
    """An empty learning curve, with `actor_params` as the best actor so far."""
    n, outputs = cfg.num_evaluations, cfg.policy_spec.action_size
    return Progress(
        env_steps=jnp.zeros((), jnp.int32),
        episodes=jnp.zeros((), jnp.int32),
        evaluations=jnp.zeros((), jnp.int32),
        eval_steps=jnp.zeros(n, jnp.int32),
        eval_returns=jnp.full(n, jnp.nan),
        eval_saturation=jnp.full(n, jnp.nan),
        eval_saturation_per_output=jnp.full((n, outputs), jnp.nan),
        eval_mean_output=jnp.full((n, outputs), jnp.nan),
        train_returns=jnp.full(n, jnp.nan),
        best_return=jnp.array(-jnp.inf, jnp.float32),
        best_actor=actor_params,
        nonfinite_events=jnp.zeros((), jnp.int32),
    )


@struct.dataclass
class RunSettings:
    """What the runs of one program may differ in beyond the cost function and the
    normalization, as traced values (`Training.init`'s `settings`): one program then trains
    several variants side by side. `default_run_settings` gives the config's."""

    exploration_noise: jnp.ndarray  # float32: TD3's action noise std (one-step DDPG: its own)
    task: TaskSettings  # the envs' energy weight, structured box and damping (`env.TaskSettings`)


def default_run_settings(cfg: TrainConfig, env: QuadrupedEnv) -> RunSettings:
    """The settings `cfg` names."""
    return RunSettings(
        exploration_noise=jnp.asarray(cfg.td3.exploration_noise, jnp.float32),
        task=env.default_settings(),
    )


def evaluation_settings(task: TaskSettings) -> TaskSettings:
    """The envs of a noise-free evaluation: the run's controller and physics, scored with the
    paper's reward (no energy term), so that runs trained with and without one share a scale."""
    return task.replace(energy_weight=jnp.zeros_like(task.energy_weight))


def cost_function(cfg: TrainConfig, early_stop) -> jnp.ndarray:
    """The run's early_stop flag: the config's unless given (possibly traced)."""
    return jnp.asarray(cfg.early_stop if early_stop is None else early_stop, bool)


def record_point(
    p: Progress, actor_params: dict, result: EpisodeResult, eval_steps, train_return
) -> Progress:
    """Append one curve point (the evaluation's `result`) and keep the best actor."""
    i = p.evaluations
    mean_return = jnp.mean(result.episode_return)
    better = mean_return > p.best_return
    return p.replace(
        evaluations=i + 1,
        eval_steps=p.eval_steps.at[i].set(eval_steps),
        eval_returns=p.eval_returns.at[i].set(mean_return),
        eval_saturation=p.eval_saturation.at[i].set(saturation(result)),
        eval_saturation_per_output=p.eval_saturation_per_output.at[i].set(
            saturation_per_output(result)
        ),
        eval_mean_output=p.eval_mean_output.at[i].set(mean_output(result)),
        train_returns=p.train_returns.at[i].set(train_return),
        best_return=jnp.maximum(mean_return, p.best_return),
        best_actor=jax.tree.map(
            lambda new, old: jnp.where(better, new, old), actor_params, p.best_actor
        ),
    )


def chunk_train_return(state) -> jax.Array:
    """Mean return of the training episodes finished in this chunk, nan if none (`state` holds
    `chunk_return` and `chunk_episodes`, as both loops' states do)."""
    mean = state.chunk_return / jnp.maximum(state.chunk_episodes, 1)
    return jnp.where(state.chunk_episodes > 0, mean, jnp.nan)


def record_evaluation(state, actor_params: dict, result: EpisodeResult):
    """Append the chunk's curve point and reset the chunk's training tallies."""
    p = state.progress
    progress = record_point(p, actor_params, result, p.env_steps, chunk_train_return(state))
    return state.replace(
        progress=progress, chunk_return=jnp.zeros(()), chunk_episodes=jnp.zeros(())
    )


def evaluate_and_record(state, env: QuadrupedEnv, policy: Callable, actor_params: dict, cfg):
    """End of a chunk: noise-free evaluation of `actor_params`, then one curve point."""
    key, eval_key = jax.random.split(state.key)
    result = evaluate(
        env,
        lambda x: policy(actor_params, x),
        eval_key,
        cfg.eval_episodes,
        state.early_stop,
        evaluation_settings(state.settings.task),
    )
    return record_evaluation(state.replace(key=key), actor_params, result)
