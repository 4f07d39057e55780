"""Flax networks of the agents.

Every affine layer uses PyTorch's default `nn.Linear` initialisation (the TD3 reference code
used it): kernel and bias ~ U(-1/sqrt(fan_in), 1/sqrt(fan_in)). Layers are named `layer_{i}`
so that a network's sizes can be read back from its parameters (`layer_sizes`), which lets
`policy(params, obs)` functions rebuild their module without a config.
"""

import dataclasses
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


@dataclasses.dataclass(frozen=True)
class InputScale:
    """A fixed affine change of a network's input, x -> (x - center) / scale: the caller, who
    knows the input's range, sets it (the identity by default)."""

    center: float = 0.0
    scale: float = 1.0

    def __call__(self, x: jax.Array) -> jax.Array:
        return (x - self.center) / self.scale


class ReturnCritic(nn.Module):
    """Bandit critic Q(c, a) -> scalar estimate of the episode return, for a context c of shape
    (..., 1) seen through `input_scale`."""

    hidden: Sequence[int] = (400, 300)
    input_scale: InputScale = InputScale()

    @nn.compact
    def __call__(self, context: jax.Array, action: jax.Array) -> jax.Array:
        inputs = jnp.concatenate([self.input_scale(context), action], axis=-1)
        return MLP((*self.hidden, 1), name="mlp")(inputs)[..., 0]


class LinearSigmoidActor(nn.Module):
    """Linear actor a = sigmoid(W input_scale(c) + b) of a context c (..., 1); actions in [0, 1]."""

    action_size: int = 16
    input_scale: InputScale = InputScale()

    @nn.compact
    def __call__(self, context: jax.Array) -> jax.Array:
        return jax.nn.sigmoid(Linear(self.action_size, name="linear")(self.input_scale(context)))


def linear_sigmoid_actor_from_params(
    params: dict, input_scale: InputScale = InputScale()
) -> LinearSigmoidActor:
    """The `LinearSigmoidActor` whose size matches `params`, seeing its input through
    `input_scale`."""
    return LinearSigmoidActor(params["params"]["linear"]["bias"].shape[-1], input_scale)
