"""How a trained run acts: its deterministic actor, (actor params, actor input) -> action, at
the run's network matmul precision. The training loops, the run folder's `load_policy`, the
evaluation and the renderer all act through `policy_function`; it imports the table of
algorithms and the config, not the training loops.
"""

import functools
from collections.abc import Callable

import jax
import jax.numpy as jnp

from mjx_quad.learn.algorithms import algorithm_spec
from mjx_quad.learn.config import NETWORK_PRECISIONS, TrainConfig

Policy = Callable[[dict, jnp.ndarray], jnp.ndarray]  # (actor params, actor input) -> action


def at_network_precision(cfg: TrainConfig, function: Callable) -> Callable:
    """`function` traced with the run's network matmul precision as the default (the env step
    keeps its physics at the highest precision inside it)."""
    precision = NETWORK_PRECISIONS[cfg.matmul_precision]

    @functools.wraps(function)
    def at_precision(*args, **kwargs):
        with jax.default_matmul_precision(precision):
            return function(*args, **kwargs)

    return at_precision


def policy_function(cfg: TrainConfig) -> Policy:
    """The deterministic actor of the run's algorithm: (actor params, actor input) -> action,
    at the run's network matmul precision."""
    return at_network_precision(cfg, algorithm_spec(cfg.algorithm).actor)
