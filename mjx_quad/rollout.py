"""Batched episodes: run envs for a fixed number of control steps and sum rewards while alive.

Every env of the batch is stepped for the whole horizon (a fixed-shape scan); an env counts
rewards and steps only until its episode ends, so early-stopped episodes are shorter.
"""

from collections.abc import Callable

import jax
import jax.numpy as jnp
from flax import struct

from mjx_quad.env import EnvState, QuadrupedEnv

Actor = Callable[[jnp.ndarray], jnp.ndarray]  # batched actor input -> batched action


@struct.dataclass
class EpisodeResult:
    """Per env of a batch: return, length in control steps, and whether physics went non-finite."""

    episode_return: jnp.ndarray  # (B,)
    length: jnp.ndarray  # (B,) int32
    nonfinite: jnp.ndarray  # (B,) bool
    fallen: jnp.ndarray  # (B,) bool: the episode ended in a fall (with or without early stop)


def run_episodes(
    env: QuadrupedEnv, states: EnvState, actor: Actor, num_steps: int | None = None
) -> tuple[EnvState, EpisodeResult]:
    """Step a batch of envs from `states` with `actor` (applied to the actor input of each obs)."""
    num_steps = num_steps or env.config.task.episode_steps
    batch = states.obs.shape[0]
    step = jax.vmap(env.step)

    def body(carry, _):
        states, alive, total, length, nonfinite, fallen = carry
        states = step(states, actor(env.actor_input(states.obs)))
        total = total + jnp.where(alive, states.reward, 0.0)
        length = length + alive.astype(jnp.int32)
        nonfinite = nonfinite | (alive & states.nonfinite)
        fallen = fallen | (alive & (states.metrics["fallen"] > 0))
        alive = alive & ~states.done
        return (states, alive, total, length, nonfinite, fallen), None

    init = (
        states,
        jnp.ones(batch, bool),
        jnp.zeros(batch),
        jnp.zeros(batch, jnp.int32),
        jnp.zeros(batch, bool),
        jnp.zeros(batch, bool),
    )
    (states, _, total, length, nonfinite, fallen), _ = jax.lax.scan(body, init, None, num_steps)
    return states, EpisodeResult(total, length, nonfinite, fallen)


def evaluate(env: QuadrupedEnv, actor: Actor, key: jax.Array, num_episodes: int) -> EpisodeResult:
    """`num_episodes` fresh episodes (new v_d draws) with a deterministic actor, in parallel."""
    states = jax.vmap(env.reset)(jax.random.split(key, num_episodes))
    return run_episodes(env, states, actor)[1]
