"""How a trained run acts: its deterministic actor, (actor params, actor input) -> action, at
the run's network matmul precision. The training loops, the run folder's `load_policy`, the
evaluation and the renderer all act through `policy_function`; it imports the agents and the
config, not the training loops.
"""

import functools
from collections.abc import Callable

import jax
import jax.numpy as jnp

from mjx_quad.learn.agents import one_step_ddpg, td3
from mjx_quad.learn.agents.networks import InputScale
from mjx_quad.learn.config import NETWORK_PRECISIONS, TrainConfig
from mjx_quad.sim.env import V_D_CENTER, V_D_HALF_RANGE

Policy = Callable[[dict, jnp.ndarray], jnp.ndarray]  # (actor params, actor input) -> action
# how one-step DDPG's networks see v_d, the highly structured actor's input: [1, 5] -> [-1, 1]
V_D_INPUT = InputScale(V_D_CENTER, V_D_HALF_RANGE)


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
    if cfg.algorithm == "one_step_ddpg":
        return at_network_precision(cfg, bandit_policy)
    return at_network_precision(cfg, td3.policy)


def bandit_policy(actor_params: dict, v_d: jnp.ndarray) -> jnp.ndarray:
    """One-step DDPG's deterministic actor of v_d (..., 1), seeing it as the task scales it."""
    return one_step_ddpg.policy(actor_params, v_d, V_D_INPUT)
