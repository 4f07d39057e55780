"""A whole training run as pure functions of a PRNG key (purejaxrl's `make_train`).

`make_train(cfg)` returns a `Training` whose `init(key)` builds the state of one run and whose
`run_chunk(state, chunk)` advances it by one evaluation period (`eval_every` env steps, then a
noise-free evaluation and best-policy tracking). `train(key)` is the whole run in one jittable
function; `jax.vmap(train)(keys)` trains many seeds at once. The command line and the study
drive `run_chunk` from the host instead (`chunk_loop`), so they can show progress and save
between chunks.

Each algorithm has its loop and its state: `loops.td3_loop` (direct, structured:
`TD3TrainState`) and `loops.ddpg_loop` (highly structured: `DDPGTrainState`); what they
share is in `loops.common`. Which loop a run takes is its algorithm's row in
`algorithms.ALGORITHMS`.
"""

import dataclasses

import jax
import jax.numpy as jnp

from mjx_quad.learn.acting import at_network_precision
from mjx_quad.learn.algorithms import algorithm_spec
from mjx_quad.learn.config import TrainConfig
from mjx_quad.learn.loops.common import (
    Progress,
    Training,
    updates_per_iteration,
)
from mjx_quad.learn.loops.ddpg_loop import DDPGTrainState
from mjx_quad.learn.loops.td3_loop import (
    TD3Schedule,
    TD3TrainState,
    td3_update,
    td3_updates,
)
from mjx_quad.sim.env import QuadrupedEnv

__all__ = [
    "DDPGTrainState",
    "Progress",
    "TD3Schedule",
    "TD3TrainState",
    "Training",
    "make_train",
    "seed_keys",
    "td3_update",
    "td3_updates",
    "updates_per_iteration",
]


def make_train(cfg: TrainConfig) -> Training:
    """Build the pure functions of a training run for `cfg` (see `run.validation.validate`).

    Their matrix products run at `cfg.matmul_precision`, except the env step's, which
    runs its physics at the highest precision by itself.
    """
    env = QuadrupedEnv(cfg.env)
    training = algorithm_spec(cfg.algorithm).loop()(cfg, env)
    return dataclasses.replace(
        training,
        init=at_network_precision(cfg, training.init),
        run_chunk=at_network_precision(cfg, training.run_chunk),
    )


def seed_keys(cfg: TrainConfig) -> jax.Array:
    """One raw PRNG key per run: fold_in(PRNGKey(seed), i)."""
    base = jax.random.PRNGKey(cfg.seed)
    return jax.vmap(lambda i: jax.random.fold_in(base, i))(jnp.arange(cfg.seeds))
