"""One-step DDPG (the paper's Algorithm 1) for the highly structured policy.

A contextual bandit: each episode takes one action a = pi(v_d) (+ noise) and yields its return
R. A critic regresses Q(v_d, a) on R (no bootstrapping, no target networks) and the linear
sigmoid actor ascends Q(v_d, pi(v_d)). v_d always has a trailing axis of size 1; both networks
see it through `input_scale`, which the caller sets from the task's range of v_d.
"""

import dataclasses
from collections.abc import Callable

import jax
import jax.numpy as jnp
import optax
from flax import struct

from mjx_quad.learn.agents import replay_buffer
from mjx_quad.learn.agents.networks import (
    InputScale,
    LinearSigmoidActor,
    ReturnCritic,
    linear_sigmoid_actor_from_params,
)
from mjx_quad.learn.agents.types import EpisodeTuple


@dataclasses.dataclass(frozen=True)
class OneStepDDPGConfig:
    """One-step DDPG hyperparameters (static and hashable: pass as a static argument to jit). The
    buffer's capacity and the random steps at the start are the caller's (`TrainConfig`)."""

    learning_rate: float = 1e-3  # Adam step size of the actor and of the critic
    batch_size: int = 100  # N: tuples sampled (with replacement) once per finished episode
    num_updates: int = 100  # K: critic steps, then as many actor steps, on that one sample
    exploration_noise: float = 0.1  # std of the gaussian action noise (then clipped to [0, 1])
    critic_hidden: tuple[int, ...] = (400, 300)  # hidden layer sizes of the critic Q(v_d, a)
    # the critic's network regresses return_scale * R (returns reach 1000); q_value undoes it
    return_scale: float = 1e-3


@struct.dataclass
class OneStepDDPGState:
    """Everything one-step DDPG learns."""

    actor_params: dict
    critic_params: dict
    actor_opt_state: optax.OptState
    critic_opt_state: optax.OptState


def _optimizer(config: OneStepDDPGConfig) -> optax.GradientTransformation:
    return optax.adam(config.learning_rate)


def init(key: jax.Array, action_size: int, config: OneStepDDPGConfig) -> OneStepDDPGState:
    """Fresh actor (2 * action_size parameters), critic and Adam states (the parameters do not
    depend on the networks' `input_scale`)."""
    actor_key, critic_key = jax.random.split(key)
    v_d, action = jnp.zeros((1,)), jnp.zeros((action_size,))
    actor_params = LinearSigmoidActor(action_size).init(actor_key, v_d)
    critic_params = ReturnCritic(config.critic_hidden).init(critic_key, v_d, action)
    optimizer = _optimizer(config)
    return OneStepDDPGState(
        actor_params=actor_params,
        critic_params=critic_params,
        actor_opt_state=optimizer.init(actor_params),
        critic_opt_state=optimizer.init(critic_params),
    )


def init_buffer(action_size: int, capacity: int) -> replay_buffer.ReplayBufferState:
    """Empty buffer of `capacity` `EpisodeTuple`s."""
    example = EpisodeTuple(
        v_d=jnp.zeros((1,)), action=jnp.zeros((action_size,)), episode_return=jnp.zeros(())
    )
    return replay_buffer.init(capacity, example)


def acting_params(state: OneStepDDPGState) -> dict:
    """The actor as it acts, for `policy` (its variables: the actor sees v_d alone)."""
    return state.actor_params


def policy(actor_params: dict, v_d: jax.Array, input_scale: InputScale) -> jax.Array:
    """Deterministic action in [0, 1]^action_size for v_d of shape (..., 1)."""
    actor = linear_sigmoid_actor_from_params(actor_params, input_scale)
    return actor.apply(actor_params, v_d)


def q_value(
    critic_params: dict,
    v_d: jax.Array,
    action: jax.Array,
    config: OneStepDDPGConfig,
    input_scale: InputScale,
) -> jax.Array:
    """Critic's estimate of the episode return, shape (...); v_d (..., 1), action (..., size)."""
    scaled = ReturnCritic(config.critic_hidden, input_scale).apply(critic_params, v_d, action)
    return scaled / config.return_scale


def explore(
    actor_params: dict,
    v_d: jax.Array,
    key: jax.Array,
    config: OneStepDDPGConfig,
    input_scale: InputScale,
) -> jax.Array:
    """Policy action plus N(0, exploration_noise) noise, clipped to [0, 1]."""
    action = policy(actor_params, v_d, input_scale)
    noise = config.exploration_noise * jax.random.normal(key, action.shape)
    return jnp.clip(action + noise, 0.0, 1.0)


def random_action(key: jax.Array, shape: tuple[int, ...]) -> jax.Array:
    """Uniform action in [0, 1] for the random phase."""
    return jax.random.uniform(key, shape)


def _descend(
    loss_fn: Callable[[dict], jax.Array],
    params: dict,
    opt_state: optax.OptState,
    optimizer: optax.GradientTransformation,
    num_steps: int,
) -> tuple[dict, optax.OptState, jax.Array]:
    """`num_steps` optimizer steps on `loss_fn`; returns params, opt state and each loss."""

    def step(
        carry: tuple[dict, optax.OptState], _: None
    ) -> tuple[tuple[dict, optax.OptState], jax.Array]:
        params, opt_state = carry
        loss, grads = jax.value_and_grad(loss_fn)(params)
        updates, opt_state = optimizer.update(grads, opt_state, params)
        return (optax.apply_updates(params, updates), opt_state), loss

    (params, opt_state), losses = jax.lax.scan(step, (params, opt_state), length=num_steps)
    return params, opt_state, losses


def update(
    state: OneStepDDPGState,
    buffer_state: replay_buffer.ReplayBufferState,
    key: jax.Array,
    config: OneStepDDPGConfig,
    input_scale: InputScale,
) -> tuple[OneStepDDPGState, dict[str, jax.Array]]:
    """Algorithm 1's update at an episode end: sample N tuples once, K critic then K actor steps.

    The buffer must hold at least one tuple. `key` draws the sample.
    """
    batch = replay_buffer.sample(buffer_state, key, config.batch_size)
    optimizer = _optimizer(config)

    def critic_loss(critic_params: dict) -> jax.Array:
        q = q_value(critic_params, batch.v_d, batch.action, config, input_scale)
        return jnp.mean(((q - batch.episode_return) * config.return_scale) ** 2)

    critic_params, critic_opt_state, critic_losses = _descend(
        critic_loss, state.critic_params, state.critic_opt_state, optimizer, config.num_updates
    )

    def actor_loss(actor_params: dict) -> jax.Array:
        action = policy(actor_params, batch.v_d, input_scale)
        return -jnp.mean(q_value(critic_params, batch.v_d, action, config, input_scale))

    actor_params, actor_opt_state, actor_losses = _descend(
        actor_loss, state.actor_params, state.actor_opt_state, optimizer, config.num_updates
    )
    state = OneStepDDPGState(
        actor_params=actor_params,
        critic_params=critic_params,
        actor_opt_state=actor_opt_state,
        critic_opt_state=critic_opt_state,
    )
    metrics = {
        "critic_loss_first": critic_losses[0],
        "critic_loss": critic_losses[-1],
        "actor_loss": actor_losses[-1],
        "return_mean": jnp.mean(batch.episode_return),
    }
    return state, metrics
