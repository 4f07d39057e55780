"""TD3 (Fujimoto et al., 2018) as pure functions over a `TD3State` pytree.

Defaults are the paper's Table III and the TD3 reference implementation. Actions live in
[-1, 1] (tanh actor); the environment maps them to its own ranges. Actor and critics see the
observations through the running statistics `observe` keeps (`agents.normalization`); a caller
that never calls it trains on raw observations, exactly.
"""

import dataclasses

import jax
import jax.numpy as jnp
import optax
from flax import struct

from mjx_quad.learn.agents import normalization
from mjx_quad.learn.agents.networks import TanhActor, TwinCritic, tanh_actor_from_params
from mjx_quad.learn.agents.types import Transition
from mjx_quad.learn.masking import apply_if


@dataclasses.dataclass(frozen=True)
class TD3Config:
    """TD3 hyperparameters (static and hashable: pass as a static argument to jit). The replay
    buffer and the random steps at the start are the caller's (`TrainConfig`)."""

    learning_rate: float = 1e-3  # Adam step size of the actor and of the critics
    discount: float = 0.99  # discount factor gamma
    exploration_noise: float = 0.1  # std of the gaussian noise added to actions while collecting
    batch_size: int = 100  # transitions per update (sampled by the caller)
    tau: float = 0.005  # soft target update rate: target <- tau * online + (1 - tau) * target
    policy_noise: float = 0.2  # std of the target policy smoothing noise
    noise_clip: float = 0.5  # the smoothing noise is clipped to [-noise_clip, noise_clip]
    policy_delay: int = 2  # one actor step and target update every this many critic steps
    actor_hidden: tuple[int, ...] = (400, 300)  # hidden layer sizes of the actor
    critic_hidden: tuple[int, ...] = (400, 300)  # hidden layer sizes of each critic
    num_critics: int = 2  # critics in the ensemble; the target is their minimum (clipped double-Q)
    # actor and critics see observations through their running mean and std (brax's
    # normalize_observations); off, the raw ones (joint speeds of tens of rad/s saturate a tanh
    # actor: docs/RESULTS.md)
    normalize_observations: bool = True


@struct.dataclass
class TD3State:
    """Everything TD3 learns or counts."""

    actor_params: dict
    critic_params: dict
    """stacked parameters of the `num_critics` critics (leading ensemble axis)"""
    target_actor_params: dict
    target_critic_params: dict
    actor_opt_state: optax.OptState
    critic_opt_state: optax.OptState
    steps: jax.Array
    """int32 number of critic updates done"""
    actor_loss: jax.Array
    """loss of the most recent actor step, so that metrics are defined on skipped steps"""
    observation_statistics: normalization.ObservationStatistics
    """what the networks' inputs are normalized with (the identity until `observe` is called)"""


def _optimizer(config: TD3Config) -> optax.GradientTransformation:
    return optax.adam(config.learning_rate)


def _critic(config: TD3Config) -> TwinCritic:
    return TwinCritic(config.critic_hidden, config.num_critics)


def init(key: jax.Array, obs_size: int, action_size: int, config: TD3Config) -> TD3State:
    """Fresh networks, targets equal to them, fresh Adam states."""
    actor_key, critic_key = jax.random.split(key)
    obs, action = jnp.zeros((obs_size,)), jnp.zeros((action_size,))
    actor_params = TanhActor(action_size, config.actor_hidden).init(actor_key, obs)
    critic_params = _critic(config).init(critic_key, obs, action)
    optimizer = _optimizer(config)
    return TD3State(
        actor_params=actor_params,
        critic_params=critic_params,
        target_actor_params=actor_params,
        target_critic_params=critic_params,
        actor_opt_state=optimizer.init(actor_params),
        critic_opt_state=optimizer.init(critic_params),
        steps=jnp.zeros((), jnp.int32),
        actor_loss=jnp.zeros(()),
        observation_statistics=normalization.init(obs_size),
    )


def observe(state: TD3State, obs: jax.Array, weight: jax.Array) -> TD3State:
    """Fold a batch of observations (n, obs_size), each counted `weight` (n,) times (0 or 1),
    into the statistics the networks normalize their inputs with."""
    stats = normalization.update(state.observation_statistics, obs, weight)
    return state.replace(observation_statistics=stats)


def acting_params(state: TD3State) -> dict:
    """The actor as it acts, for `policy`: its variables and the observation mean and std it
    normalizes with (what the trainer evaluates and keeps as a run's best actor)."""
    mean, std = normalization.mean_and_std(state.observation_statistics)
    return {**state.actor_params, "observation_mean": mean, "observation_std": std}


def _actor(actor_params: dict, normalized_obs: jax.Array) -> jax.Array:
    return tanh_actor_from_params(actor_params).apply(actor_params, normalized_obs)


def policy(actor_params: dict, obs: jax.Array) -> jax.Array:
    """Deterministic action in [-1, 1] for obs of shape (..., obs_size). `actor_params` is the
    actor's variables, or `acting_params` (then obs is normalized with its mean and std)."""
    if "observation_mean" in actor_params:
        obs = (obs - actor_params["observation_mean"]) / actor_params["observation_std"]
        actor_params = {"params": actor_params["params"]}
    return _actor(actor_params, obs)


def q_values(
    critic_params: dict, obs: jax.Array, action: jax.Array, config: TD3Config
) -> jax.Array:
    """Q of every critic, shape (num_critics, ...) for obs (..., obs_size), action (..., size)."""
    return _critic(config).apply(critic_params, obs, action)


def explore(
    actor_params: dict,
    obs: jax.Array,
    key: jax.Array,
    config: TD3Config,
    noise_std: jax.Array | float | None = None,
) -> jax.Array:
    """Policy action plus N(0, noise_std) noise, clipped to [-1, 1]; `noise_std` (possibly
    traced) defaults to the config's `exploration_noise`."""
    action = policy(actor_params, obs)
    if noise_std is None:
        noise_std = config.exploration_noise
    noise = noise_std * jax.random.normal(key, action.shape)
    return jnp.clip(action + noise, -1.0, 1.0)


def random_action(key: jax.Array, shape: tuple[int, ...]) -> jax.Array:
    """Uniform action in [-1, 1] for the random phase."""
    return jax.random.uniform(key, shape, minval=-1.0, maxval=1.0)


def _weighted_mean(x: jax.Array, weight: jax.Array | None) -> jax.Array:
    """Mean over the last (batch) axis; with weights, sum(w x) / sum(w) (0 if all are 0)."""
    if weight is None:
        return jnp.mean(x, axis=-1)
    return jnp.sum(weight * x, axis=-1) / jnp.maximum(jnp.sum(weight), 1.0)


def _actor_step(
    state: TD3State, batch: Transition, weight: jax.Array | None, config: TD3Config
) -> TD3State:
    """One actor step on -Q_1(s, pi(s)), then soft updates of both targets (`batch`'s
    observations already normalized)."""
    optimizer = _optimizer(config)

    def loss_fn(actor_params: dict) -> jax.Array:
        q = q_values(state.critic_params, batch.obs, _actor(actor_params, batch.obs), config)
        return -_weighted_mean(q[0], weight)  # TD3 ascends the first critic only

    loss, grads = jax.value_and_grad(loss_fn)(state.actor_params)
    updates, actor_opt_state = optimizer.update(grads, state.actor_opt_state, state.actor_params)
    actor_params = optax.apply_updates(state.actor_params, updates)
    return state.replace(
        actor_params=actor_params,
        actor_opt_state=actor_opt_state,
        target_actor_params=optax.incremental_update(
            actor_params, state.target_actor_params, config.tau
        ),
        target_critic_params=optax.incremental_update(
            state.critic_params, state.target_critic_params, config.tau
        ),
        actor_loss=loss,
    )


def update(
    state: TD3State,
    batch: Transition,
    key: jax.Array,
    config: TD3Config,
    weight: jax.Array | None = None,
    actor_step: jax.Array | bool | None = None,
) -> tuple[TD3State, dict[str, jax.Array]]:
    """One TD3 update on a batch of transitions (leading axis batch_size).

    A critic step with target policy smoothing and clipped double-Q every call; an actor step
    and the soft target update on every `policy_delay`-th call (the 2nd, 4th, ... for delay 2).
    `key` draws the target policy smoothing noise. `weight` (batch_size,), if given, weights
    each transition in both losses (0 drops it). `actor_step`, if given, says whether this call
    is a `policy_delay`-th one instead of the step counter: a caller that knows it for all runs
    at once passes an unbatched flag, so that under `vmap` the actor step is skipped for real
    rather than computed and discarded (a batched `lax.cond` runs both branches).
    """
    optimizer = _optimizer(config)
    stats = state.observation_statistics
    batch = batch.replace(
        obs=normalization.normalize(batch.obs, stats),
        next_obs=normalization.normalize(batch.next_obs, stats),
    )

    noise = config.policy_noise * jax.random.normal(key, batch.action.shape)
    noise = jnp.clip(noise, -config.noise_clip, config.noise_clip)
    next_action = jnp.clip(_actor(state.target_actor_params, batch.next_obs) + noise, -1.0, 1.0)
    next_q = q_values(state.target_critic_params, batch.next_obs, next_action, config)
    next_q = jnp.min(next_q, axis=0)
    # Bootstrap through time-limit truncations (terminated = 0), not through terminations.
    target = batch.reward + config.discount * (1.0 - batch.terminated) * next_q

    def loss_fn(critic_params: dict) -> tuple[jax.Array, jax.Array]:
        q = q_values(critic_params, batch.obs, batch.action, config)
        # Sum over the critics of each one's MSE, as in the TD3 reference code.
        return jnp.sum(_weighted_mean((q - target) ** 2, weight)), q

    (critic_loss, q), grads = jax.value_and_grad(loss_fn, has_aux=True)(state.critic_params)
    updates, critic_opt_state = optimizer.update(grads, state.critic_opt_state, state.critic_params)
    state = state.replace(
        critic_params=optax.apply_updates(state.critic_params, updates),
        critic_opt_state=critic_opt_state,
        steps=state.steps + 1,
    )

    if actor_step is None:
        actor_step = state.steps % config.policy_delay == 0
    state = apply_if(actor_step, lambda s: _actor_step(s, batch, weight, config), state)
    metrics = {"critic_loss": critic_loss, "actor_loss": state.actor_loss, "q_mean": jnp.mean(q)}
    return state, metrics
