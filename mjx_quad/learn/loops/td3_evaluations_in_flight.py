"""TD3's overlapped evaluations (`overlap_evaluation=true`): slot j steps `eval_episodes` envs
with a frozen copy of the actor of the chunk that started it, in one batch with the training
envs, until its point is recorded `slots` chunks later (a whole episode's worth of steps). On a
GPU a batch of both costs little more than one. The keys, starts and actors are those of an
evaluation at the chunk's end (the physics of a wider batch rounds differently, though, so long
episodes come out as another draw).
"""

from collections.abc import Callable

import jax
import jax.numpy as jnp
from flax import struct

from mjx_quad.learn.agents import td3
from mjx_quad.learn.config import TrainConfig
from mjx_quad.learn.loops.common import (
    Progress,
    chunk_train_return,
    concat,
    evaluation_settings,
    record_point,
    split,
)
from mjx_quad.learn.masking import keep_if
from mjx_quad.sim.env import EnvState, QuadrupedEnv, TaskSettings
from mjx_quad.sim.rollout import EpisodeResult, reset_batch
from mjx_quad.sim.saturation import centred_output, saturated_outputs


@struct.dataclass
class EvaluationsInFlight:
    """The evaluations a TD3 run steps beside its training envs, one per slot."""

    env_state: EnvState  # (slots, eval_episodes, ...)
    actor_params: dict  # (slots, ...) the actor each slot evaluates
    episode_return: jnp.ndarray  # (slots, eval_episodes) rewards summed until the episode ends
    length: jnp.ndarray  # (slots, eval_episodes) int32: steps until the episode ends
    # (slots, eval_episodes, action_size) as `EpisodeResult.saturated_per_output`
    saturated_per_output: jnp.ndarray
    centred_output: jnp.ndarray  # (slots, eval_episodes, action_size) as `EpisodeResult`'s
    alive: jnp.ndarray  # (slots, eval_episodes) bool: the episode has not ended
    eval_steps: jnp.ndarray  # (slots,) int32: the run's env steps when the actor was taken
    train_return: jnp.ndarray  # (slots,) mean return of that chunk's training episodes (or nan)


def init(
    env: QuadrupedEnv,
    key: jax.Array,
    n_eval: int,
    slots: int,
    agent: td3.TD3State,
    early_stop,
    settings: TaskSettings,
) -> EvaluationsInFlight:
    """Empty slots: stepped (their results unused) until a chunk's end fills them."""
    idle = reset_batch(env, key, n_eval, early_stop, evaluation_settings(settings))
    return EvaluationsInFlight(
        env_state=jax.tree.map(lambda x: jnp.stack([x] * slots), idle),
        actor_params=jax.tree.map(lambda x: jnp.stack([x] * slots), td3.acting_params(agent)),
        episode_return=jnp.zeros((slots, n_eval)),
        length=jnp.zeros((slots, n_eval), jnp.int32),
        saturated_per_output=jnp.zeros((slots, n_eval, env.action_size)),
        centred_output=jnp.zeros((slots, n_eval, env.action_size)),
        alive=jnp.zeros((slots, n_eval), bool),
        eval_steps=jnp.zeros(slots, jnp.int32),
        train_return=jnp.full(slots, jnp.nan),
    )


def with_training_envs(training_envs: EnvState, f: EvaluationsInFlight) -> EnvState:
    """The training envs, then the slots' envs (slot by slot), as one batch."""
    slots, episodes = f.env_state.reward.shape
    flat = jax.tree.map(lambda x: x.reshape((slots * episodes,) + x.shape[2:]), f.env_state)
    return concat(training_envs, flat)


def step_with_training_envs(
    env: QuadrupedEnv,
    policy: Callable,
    batch_step: Callable,
    training_envs: EnvState,
    f: EvaluationsInFlight,
    action: jax.Array,
) -> tuple[EnvState, EvaluationsInFlight]:
    """One step of the training envs (`action`) and of every slot (its actor's action)."""
    slots, n_eval = f.env_state.reward.shape
    eval_action = jax.vmap(lambda params, obs: policy(params, env.actor_input(obs)))(
        f.actor_params, f.env_state.obs
    )
    eval_action = eval_action.reshape(slots * n_eval, action.shape[-1])
    stepped = batch_step(
        with_training_envs(training_envs, f), jnp.concatenate([action, eval_action])
    )
    next_state, evals = split(stepped, action.shape[0])
    evals = jax.tree.map(lambda x: x.reshape((slots, n_eval) + x.shape[1:]), evals)
    eval_action = eval_action.reshape(slots, n_eval, -1)
    low, live = env.policy.action_low, f.alive[..., None]
    return next_state, f.replace(
        env_state=evals,
        episode_return=f.episode_return + jnp.where(f.alive, evals.reward, 0.0),
        length=f.length + f.alive.astype(jnp.int32),
        saturated_per_output=f.saturated_per_output
        + jnp.where(live, saturated_outputs(eval_action, low), 0.0),
        centred_output=f.centred_output + jnp.where(live, centred_output(eval_action, low), 0.0),
        alive=f.alive & ~evals.done,
    )


def _record_slot(progress: Progress, f: EvaluationsInFlight, j, holds_point) -> Progress:
    """The point of slot j, which has run a whole episode, if it `holds_point` (the first
    chunks' slots are still empty)."""
    n_eval = f.episode_return.shape[1]
    result = EpisodeResult(
        episode_return=f.episode_return[j],
        length=f.length[j],
        nonfinite=jnp.zeros(n_eval, bool),  # not used by a curve point
        fallen=jnp.zeros(n_eval, bool),
        saturated_per_output=f.saturated_per_output[j],
        centred_output=f.centred_output[j],
    )
    actor = jax.tree.map(lambda x: x[j], f.actor_params)
    point = record_point(progress, actor, result, f.eval_steps[j], f.train_return[j])
    return keep_if(holds_point, point, progress)


def _refill_slot(env: QuadrupedEnv, state, j, eval_key, starting) -> EvaluationsInFlight:
    """Slot j with a fresh evaluation of the current actor, where `starting`."""
    f = state.in_flight
    n_eval = f.episode_return.shape[1]

    def put(slots_value, new):
        return jax.tree.map(
            lambda all_, x: all_.at[j].set(jnp.where(starting, x, all_[j])), slots_value, new
        )

    return f.replace(
        env_state=put(
            f.env_state,
            reset_batch(
                env, eval_key, n_eval, state.early_stop, evaluation_settings(state.settings.task)
            ),
        ),
        actor_params=put(f.actor_params, td3.acting_params(state.agent)),
        episode_return=put(f.episode_return, jnp.zeros(n_eval)),
        length=put(f.length, jnp.zeros(n_eval, jnp.int32)),
        saturated_per_output=put(f.saturated_per_output, jnp.zeros((n_eval, env.action_size))),
        centred_output=put(f.centred_output, jnp.zeros((n_eval, env.action_size))),
        alive=put(f.alive, jnp.ones(n_eval, bool)),
        eval_steps=put(f.eval_steps, state.progress.env_steps),
        train_return=put(f.train_return, chunk_train_return(state)),
    )


def rotate(env: QuadrupedEnv, cfg: TrainConfig, state, chunk: jax.Array):
    """The end of chunk `chunk` (0-based): record the oldest slot's point, then refill that slot
    with the evaluation a chunk's end would run without the overlap (its key and starts)."""
    slots = state.in_flight.eval_steps.shape[0]
    j = chunk % slots
    starting = chunk < cfg.num_evaluations
    key, eval_key = jax.random.split(state.key)
    return state.replace(
        key=jnp.where(starting, key, state.key),
        progress=_record_slot(state.progress, state.in_flight, j, chunk >= slots),
        chunk_return=jnp.zeros(()),
        chunk_episodes=jnp.zeros(()),
        in_flight=_refill_slot(env, state, j, eval_key, starting),
    )
