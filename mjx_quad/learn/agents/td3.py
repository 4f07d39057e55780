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


def _networks(
    key: jax.Array, obs_size: int, action_size: int, config: TD3Config
) -> tuple[dict, dict]:
    actor_key, critic_key = jax.random.split(key)
    obs, action = jnp.zeros((obs_size,)), jnp.zeros((action_size,))
    actor_params = TanhActor(action_size, config.actor_hidden).init(actor_key, obs)
    return actor_params, _critic(config).init(critic_key, obs, action)


def _padded_networks(actor_params: dict, critic_params: dict, padding: int) -> tuple[dict, dict]:
    """The networks with `padding` more actions: zero weights to the actor's new outputs and
    from the critics' new inputs (the action is the last part of a critic's input)."""
    mlp = actor_params["params"]["mlp"]
    last = f"layer_{len(mlp) - 1}"
    out = {
        "kernel": jnp.pad(mlp[last]["kernel"], ((0, 0), (0, padding))),
        "bias": jnp.pad(mlp[last]["bias"], (0, padding)),
    }
    actor = {"params": {"mlp": {**mlp, last: out}}}
    critic_mlp = critic_params["params"]["ensemble"]["mlp"]
    first = critic_mlp["layer_0"]
    first = {**first, "kernel": jnp.pad(first["kernel"], ((0, 0), (0, padding), (0, 0)))}
    critic = {"params": {"ensemble": {"mlp": {**critic_mlp, "layer_0": first}}}}
    return actor, critic


def member_actor(actor_params: dict, action_size: int) -> dict:
    """A padded actor (or its `acting_params`) cut to its first `action_size` outputs: the
    member's own actor, as `policy` runs it. Weights left to the cut outputs mean their
    actions were not masked: a ValueError (the padding must stay zero, `init_member`)."""
    mlp = actor_params["params"]["mlp"]
    last = f"layer_{len(mlp) - 1}"
    if any(jnp.any(v[..., action_size:] != 0) for v in mlp[last].values()):
        raise ValueError("a padded actor's unused outputs have weights: they were not masked")
    out = {k: v[..., :action_size] for k, v in mlp[last].items()}
    return {**actor_params, "params": {"mlp": {**mlp, last: out}}}


def init(key: jax.Array, obs_size: int, action_size: int, config: TD3Config) -> TD3State:
    """Fresh networks, targets equal to them, fresh Adam states."""
    return _fresh_state(*_networks(key, obs_size, action_size, config), obs_size, config)


def anchored_actor(actor_params: dict, initial_action: jax.Array) -> dict:
    """The actor with its last layer's kernel zero and its bias atanh(`initial_action`): it
    outputs `initial_action` (each entry in (-1, 1)) for every input at the start."""
    mlp = actor_params["params"]["mlp"]
    last = f"layer_{len(mlp) - 1}"
    out = {
        "kernel": jnp.zeros_like(mlp[last]["kernel"]),
        "bias": jnp.arctanh(jnp.asarray(initial_action, mlp[last]["bias"].dtype)),
    }
    return {**actor_params, "params": {"mlp": {**mlp, last: out}}}


def init_anchored(
    key: jax.Array, obs_size: int, initial_action: jax.Array, config: TD3Config
) -> TD3State:
    """`init` with the actor `anchored_actor` makes: it starts at `initial_action`."""
    actor, critic = _networks(key, obs_size, len(initial_action), config)
    return _fresh_state(anchored_actor(actor, initial_action), critic, obs_size, config)


def init_member(
    key: jax.Array,
    obs_size: int,
    member_sizes: tuple[int, ...],
    member: jax.Array | int,
    config: TD3Config,
) -> TD3State:
    """A fresh agent of a padded policy's member `member` (possibly traced): the networks `init`
    makes at its own action size from `key`, zero-padded to the widest member's. With the
    padded actions masked (`explore`, `update`), the padding's weights stay zero, and the
    member learns as its own program would from the same networks."""
    full = max(member_sizes)
    networks = [
        _padded_networks(*_networks(key, obs_size, size, config), full - size)
        for size in member_sizes
    ]
    actor, critic = jax.tree.map(lambda *x: jnp.stack(x)[member], *networks)
    return _fresh_state(actor, critic, obs_size, config)


def _fresh_state(
    actor_params: dict, critic_params: dict, obs_size: int, config: TD3Config
) -> TD3State:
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
    action_mask: jax.Array | None = None,
) -> jax.Array:
    """Policy action plus N(0, noise_std) noise, clipped to [-1, 1]; `noise_std` (possibly
    traced) defaults to the config's `exploration_noise`. `action_mask` (action_size,), if
    given, zeroes the entries it holds 0 at (a padded policy's unused outputs)."""
    action = policy(actor_params, obs)
    if noise_std is None:
        noise_std = config.exploration_noise
    noise = noise_std * jax.random.normal(key, action.shape)
    return _masked(jnp.clip(action + noise, -1.0, 1.0), action_mask)


def _masked(action: jax.Array, action_mask: jax.Array | None) -> jax.Array:
    return action if action_mask is None else action * action_mask


def random_action(key: jax.Array, shape: tuple[int, ...]) -> jax.Array:
    """Uniform action in [-1, 1] for the random phase."""
    return jax.random.uniform(key, shape, minval=-1.0, maxval=1.0)


def _weighted_mean(x: jax.Array, weight: jax.Array | None) -> jax.Array:
    """Mean over the last (batch) axis; with weights, sum(w x) / sum(w) (0 if all are 0)."""
    if weight is None:
        return jnp.mean(x, axis=-1)
    return jnp.sum(weight * x, axis=-1) / jnp.maximum(jnp.sum(weight), 1.0)


def _actor_step(
    state: TD3State,
    batch: Transition,
    weight: jax.Array | None,
    action_mask: jax.Array | None,
    config: TD3Config,
) -> TD3State:
    """One actor step on -Q_1(s, pi(s)), then soft updates of both targets (`batch`'s
    observations already normalized)."""
    optimizer = _optimizer(config)

    def loss_fn(actor_params: dict) -> jax.Array:
        action = _masked(_actor(actor_params, batch.obs), action_mask)
        q = q_values(state.critic_params, batch.obs, action, config)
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
    action_mask: jax.Array | None = None,
) -> tuple[TD3State, dict[str, jax.Array]]:
    """One TD3 update on a batch of transitions (leading axis batch_size).

    A critic step with target policy smoothing and clipped double-Q every call; an actor step
    and the soft target update on every `policy_delay`-th call (the 2nd, 4th, ... for delay 2).
    `key` draws the target policy smoothing noise. `weight` (batch_size,), if given, weights
    each transition in both losses (0 drops it). `actor_step`, if given, says whether this call
    is a `policy_delay`-th one instead of the step counter: a caller that knows it for all runs
    at once passes an unbatched flag, so that under `vmap` the actor step is skipped for real
    rather than computed and discarded (a batched `lax.cond` runs both branches).
    `action_mask` (action_size,), if given, zeroes the target's and the actor step's actions
    where it is 0, as `explore` zeroes the stored ones: a padded policy's unused outputs then
    reach neither critic, so their weights never move.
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
    next_action = _masked(next_action, action_mask)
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
    state = apply_if(
        actor_step, lambda s: _actor_step(s, batch, weight, action_mask, config), state
    )
    metrics = {"critic_loss": critic_loss, "actor_loss": state.actor_loss, "q_mean": jnp.mean(q)}
    return state, metrics
