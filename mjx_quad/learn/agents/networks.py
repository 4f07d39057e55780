"""Flax networks of the agents.

Every affine layer uses PyTorch's default `nn.Linear` initialisation (the TD3 reference code
used it): kernel and bias ~ U(-1/sqrt(fan_in), 1/sqrt(fan_in)). Layers are named `layer_{i}`
so that a network's sizes can be read back from its parameters (`layer_sizes`), which lets
`policy(params, obs)` functions rebuild their module without a config.
"""

import math
from collections.abc import Sequence

import jax
import jax.numpy as jnp
from flax import linen as nn


class Linear(nn.Module):
    """Affine layer x @ kernel + bias with PyTorch's default initialisation."""

    features: int

    @nn.compact
    def __call__(self, x: jax.Array) -> jax.Array:
        fan_in = x.shape[-1]
        bound = 1.0 / math.sqrt(fan_in)

        def uniform(key: jax.Array, shape: tuple[int, ...]) -> jax.Array:
            return jax.random.uniform(key, shape, jnp.float32, -bound, bound)

        kernel = self.param("kernel", uniform, (fan_in, self.features))
        bias = self.param("bias", uniform, (self.features,))
        return x @ kernel + bias


class MLP(nn.Module):
    """Stack of `Linear` layers with ReLU between them and none after the last."""

    layer_sizes: Sequence[int]

    @nn.compact
    def __call__(self, x: jax.Array) -> jax.Array:
        for i, size in enumerate(self.layer_sizes):
            if i > 0:
                x = nn.relu(x)
            x = Linear(size, name=f"layer_{i}")(x)
        return x


def layer_sizes(mlp_params: dict) -> tuple[int, ...]:
    """Output size of each layer of an `MLP`, read from its parameter dict."""
    return tuple(mlp_params[f"layer_{i}"]["bias"].shape[-1] for i in range(len(mlp_params)))


class TanhActor(nn.Module):
    """Deterministic actor obs -> tanh(MLP(obs)), actions in [-1, 1]."""

    action_size: int
    hidden: Sequence[int] = (400, 300)

    @nn.compact
    def __call__(self, obs: jax.Array) -> jax.Array:
        return jnp.tanh(MLP((*self.hidden, self.action_size), name="mlp")(obs))


# |pre-activation| beyond which an actor output counts as saturated: tanh'(3) < 0.01, so such an
# output barely moves under the actor's gradient and the action sits at its range's end
SATURATION_LEVEL = 3.0


def centred_output(action: jax.Array, action_low: float) -> jax.Array:
    """The action centred to [-1, 1], output by output: a = tanh(u) itself for actions in
    [-1, 1] (`action_low` -1), 2a - 1 = tanh(u / 2) for a = sigmoid(u) in [0, 1] (`action_low`
    0). Near ±1, the output sits at one end of its range."""
    if action_low == -1.0:
        return action
    if action_low == 0.0:
        return 2.0 * action - 1.0
    raise ValueError(f"actions start at -1 (tanh) or 0 (sigmoid), not {action_low}")


def saturated_outputs(action: jax.Array, action_low: float) -> jax.Array:
    """Per output (bool, the action's shape): its pre-activation |u| > 3, read off the action
    itself through `centred_output` (tanh(u), or tanh(u / 2) for a sigmoid)."""
    centred = centred_output(action, action_low)
    level = SATURATION_LEVEL if action_low == -1.0 else SATURATION_LEVEL / 2
    return jnp.abs(centred) > jnp.tanh(level)


def saturated_fraction(action: jax.Array, action_low: float) -> jax.Array:
    """Fraction of each action's outputs (last axis) whose pre-activation |u| > 3
    (`saturated_outputs`)."""
    return jnp.mean(saturated_outputs(action, action_low), axis=-1)


def tanh_actor_from_params(params: dict) -> TanhActor:
    """The `TanhActor` whose layer sizes match `params`."""
    *hidden, action_size = layer_sizes(params["params"]["mlp"])
    return TanhActor(action_size, tuple(hidden))


class Critic(nn.Module):
    """Q(x, a) -> scalar: an MLP on x ⊕ a with one output, squeezed."""

    hidden: Sequence[int] = (400, 300)

    @nn.compact
    def __call__(self, x: jax.Array, action: jax.Array) -> jax.Array:
        inputs = jnp.concatenate([x, action], axis=-1)
        return MLP((*self.hidden, 1), name="mlp")(inputs)[..., 0]


class TwinCritic(nn.Module):
    """`num_critics` independent critics with stacked parameters; returns (num_critics, *batch)."""

    hidden: Sequence[int] = (400, 300)
    num_critics: int = 2

    @nn.compact
    def __call__(self, obs: jax.Array, action: jax.Array) -> jax.Array:
        ensemble = nn.vmap(
            Critic,
            variable_axes={"params": 0},
            split_rngs={"params": True},
            in_axes=None,
            out_axes=0,
            axis_size=self.num_critics,
        )
        return ensemble(self.hidden, name="ensemble")(obs, action)


# v_d in m/s enters both bandit networks as (v_d - 3) / 2, i.e. [1, 5] -> [-1, 1]: a fixed affine
# change of the input that keeps the actor linear in v_d (still 32 parameters) but stops the
# sigmoid from starting saturated and conditions the critic's first layer.
VELOCITY_CENTER = 3.0
VELOCITY_SCALE = 2.0


def normalize_velocity(v_d: jax.Array) -> jax.Array:
    """Desired speed (m/s) to the networks' input range."""
    return (v_d - VELOCITY_CENTER) / VELOCITY_SCALE


class ReturnCritic(nn.Module):
    """Bandit critic Q(v_d, a) -> scalar estimate of the episode return (v_d of shape (..., 1))."""

    hidden: Sequence[int] = (400, 300)

    @nn.compact
    def __call__(self, v_d: jax.Array, action: jax.Array) -> jax.Array:
        inputs = jnp.concatenate([normalize_velocity(v_d), action], axis=-1)
        return MLP((*self.hidden, 1), name="mlp")(inputs)[..., 0]


class LinearSigmoidActor(nn.Module):
    """Linear actor a = sigmoid(W (v_d - 3) / 2 + b); v_d (..., 1) in m/s, actions in [0, 1]."""

    action_size: int = 16

    @nn.compact
    def __call__(self, v_d: jax.Array) -> jax.Array:
        return jax.nn.sigmoid(Linear(self.action_size, name="linear")(normalize_velocity(v_d)))


def linear_sigmoid_actor_from_params(params: dict) -> LinearSigmoidActor:
    """The `LinearSigmoidActor` whose size matches `params`."""
    return LinearSigmoidActor(params["params"]["linear"]["bias"].shape[-1])
