"""Batched episodes: step a batch of envs until every episode has ended, summing rewards.

The loop is a `while_loop` that stops once all envs of the batch are done (or after `num_steps`),
so a batch of early-stopped episodes costs only as many steps as its longest episode. An env
counts rewards, steps and its actor's saturated (and centred) outputs only until its own episode
ends.
"""

from collections.abc import Callable

import jax
import jax.numpy as jnp
from flax import struct

from mjx_quad.sim import physics_backend
from mjx_quad.sim.env import EnvState, QuadrupedEnv, TaskSettings
from mjx_quad.sim.saturation import centred_output, saturated_outputs

Actor = Callable[[jnp.ndarray], jnp.ndarray]  # batched actor input -> batched action


@struct.dataclass
class EpisodeResult:
    """Per env of a batch: return, length in control steps, and whether physics went non-finite."""

    episode_return: jnp.ndarray  # (B,)
    length: jnp.ndarray  # (B,) int32
    nonfinite: jnp.ndarray  # (B,) bool
    fallen: jnp.ndarray  # (B,) bool: the episode ended in a fall (with or without early stop)
    # (B, action_size) summed over the steps: 1 where that output's |pre-activation| > 3
    saturated_per_output: jnp.ndarray
    # (B, action_size) summed over the steps: each output centred to [-1, 1]
    # (`saturation.centred_output`)
    centred_output: jnp.ndarray

    @property
    def saturated(self) -> jnp.ndarray:
        """(B,) summed over the steps: the share of the action's outputs with |pre-act.| > 3."""
        return jnp.mean(self.saturated_per_output, axis=-1)


def _per_live_step(summed: jnp.ndarray, results: EpisodeResult) -> jnp.ndarray:
    """A (B, ...) sum over the steps of a batch's episodes as a mean over all their steps
    (every episode weighted by its length); 0 for empty episodes."""
    return jnp.sum(summed, axis=0) / jnp.maximum(jnp.sum(results.length), 1)


def saturation(results: EpisodeResult) -> jnp.ndarray:
    """The share of the actor's outputs over all steps of a batch's episodes whose
    pre-activation |u| exceeds 3 (`saturation.saturated_fraction`); 0 for empty episodes."""
    return _per_live_step(results.saturated, results)


def saturation_per_output(results: EpisodeResult) -> jnp.ndarray:
    """(action_size,) per output: the share of all steps of a batch's episodes at which its
    pre-activation |u| exceeds 3 (`saturation.saturated_outputs`); 0 for empty episodes."""
    return _per_live_step(results.saturated_per_output, results)


def mean_output(results: EpisodeResult) -> jnp.ndarray:
    """(action_size,) per output: its mean over all steps of a batch's episodes, centred to
    [-1, 1] (`saturation.centred_output`; near ±1: collapsed onto one end); 0 for empty episodes."""
    return _per_live_step(results.centred_output, results)


def run_episodes(
    env: QuadrupedEnv,
    states: EnvState,
    actor: Actor,
    num_steps: int | None = None,
    active: jax.Array | bool = True,
) -> tuple[EnvState, EpisodeResult]:
    """Step a batch of envs from `states` with `actor` (applied to the actor input of each obs)
    until every episode is done or `num_steps` have passed.

    `active=False` returns at once with empty episodes. Under `vmap` a loop runs as long as its
    longest member, so a caller whose own loop is batched passes its loop predicate here: members
    that loop no longer (their results are thrown away) then stop holding the batch's rollout.
    """
    num_steps = num_steps or env.config.task.episode_steps
    batch = states.obs.shape[0]
    step = jax.vmap(env.step)

    def body(carry):
        t, states, alive, total, length, nonfinite, fallen, per_output, centred = carry
        action = actor(env.actor_input(states.obs))
        states = step(states, action)
        low, live = env.policy.action_low, alive[:, None]
        per_output = per_output + jnp.where(live, saturated_outputs(action, low), 0.0)
        centred = centred + jnp.where(live, centred_output(action, low), 0.0)
        total = total + jnp.where(alive, states.reward, 0.0)
        length = length + alive.astype(jnp.int32)
        nonfinite = nonfinite | (alive & states.nonfinite)
        fallen = fallen | (alive & (states.metrics["fallen"] > 0))
        alive = alive & ~states.done
        sums = (total, length, nonfinite, fallen, per_output, centred)
        return t + 1, states, alive, *sums

    def running(carry):
        t, _, alive = carry[:3]
        return (t < num_steps) & jnp.any(alive)

    init = (
        jnp.zeros((), jnp.int32),
        states,
        jnp.full(batch, active, bool),
        jnp.zeros(batch),
        jnp.zeros(batch, jnp.int32),
        jnp.zeros(batch, bool),
        jnp.zeros(batch, bool),
        jnp.zeros((batch, env.policy.action_size)),
        jnp.zeros((batch, env.policy.action_size)),
    )
    _, states, _, *sums = jax.lax.while_loop(running, body, init)
    return states, EpisodeResult(*sums)


def reset_batch(
    env: QuadrupedEnv,
    key: jax.Array,
    n: int,
    early_stop: jnp.ndarray | bool | None = None,
    settings: TaskSettings | None = None,
) -> EnvState:
    """`n` fresh episodes (new v_d draws from `key`) under one cost function and one set of
    task settings (both default to the env's config)."""

    def reset(k):
        return env.reset(k, early_stop=early_stop, settings=settings)

    return jax.vmap(reset)(jax.random.split(key, n))


def replace_done(done: jax.Array, fresh: EnvState, states: EnvState) -> EnvState:
    """The batch `states` with the envs where `done` (B,) replaced by those of `fresh`; of their
    physics data, only the state (`physics_backend.select_state`)."""
    without_data = [s.replace(data=None) for s in (fresh, states)]
    rest = physics_backend.where_per_world(done, *without_data)
    return rest.replace(data=physics_backend.select_state(done, fresh.data, states.data))


def evaluate(
    env: QuadrupedEnv,
    actor: Actor,
    key: jax.Array,
    num_episodes: int,
    early_stop: jnp.ndarray | bool | None = None,
    settings: TaskSettings | None = None,
) -> EpisodeResult:
    """`num_episodes` fresh episodes (new v_d draws) with a deterministic actor, in parallel."""
    starts = reset_batch(env, key, num_episodes, early_stop, settings)
    return run_episodes(env, starts, actor)[1]
