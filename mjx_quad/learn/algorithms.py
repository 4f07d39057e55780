"""The table of algorithms: each name -> what the rest of the package needs of it (its
hyperparameters' type and the `TrainConfig` field that holds them, its training loop, the
policies it trains, its deterministic actor, and the rules a config of it must keep). Every
choice by algorithm is a look-up here: `make_train` builds the row's loop, `acting` acts with its
actor, the command line's validation runs its checks and a resumed run is checked against its
chunk overshoot. Adding an algorithm is its agent, its loop, its `TrainConfig` field and a row.

A row names its training loop by module and function, as gymnasium's entry points do, and the
loop is imported when a run is built, so that acting through this table (evaluate, render)
loads no training loop.
"""

import dataclasses
import importlib
from collections.abc import Callable

import jax.numpy as jnp

from mjx_quad.errors import ConfigError
from mjx_quad.learn.agents import one_step_ddpg, td3
from mjx_quad.learn.agents.networks import InputScale
from mjx_quad.sim.env import V_D_CENTER, V_D_HALF_RANGE
from mjx_quad.sim.policies import POLICIES

Checks = list[tuple[bool, str]]  # (holds, the sentence when it does not)
# how one-step DDPG's networks see v_d, the highly structured actor's input: [1, 5] -> [-1, 1]
V_D_INPUT = InputScale(V_D_CENTER, V_D_HALF_RANGE)


def bandit_policy(actor_params: dict, v_d: jnp.ndarray) -> jnp.ndarray:
    """One-step DDPG's deterministic actor of v_d (..., 1), seeing it as the task scales it."""
    return one_step_ddpg.policy(actor_params, v_d, V_D_INPUT)


@dataclasses.dataclass(frozen=True)
class AlgorithmSpec:
    """One row of the table. Its functions take the run's `TrainConfig` (this module comes
    before `config`, which asks it for the algorithm of a run's policy)."""

    title: str  # how the messages name it
    config_field: str  # the TrainConfig field that holds its hyperparameters
    config_type: type  # their type; an unused algorithm's field keeps its default
    policies: tuple[str, ...]  # the policies it trains
    training_loop: str  # "module:function" of its loop factory, (cfg, env) -> Training
    actor: Callable  # its deterministic actor: (actor params, actor input) -> action
    agent_checks: Callable[..., Checks]  # its hyperparameters' ranges
    size_checks: Callable[..., Checks]  # how its envs, buffer and chunks agree
    chunk_overshoot: Callable[..., int]  # env steps a chunk may run past its target

    def loop(self) -> Callable:
        """Its loop factory, (cfg, env) -> Training, its module imported now."""
        module, _, name = self.training_loop.partition(":")
        return getattr(importlib.import_module(module), name)


def _network_checks(name: str, a) -> Checks:
    """What every agent's hyperparameters must hold; `name` is their field."""
    return [
        (a.learning_rate > 0, f"{name}.learning_rate must be positive, got {a.learning_rate}"),
        (a.batch_size >= 1, f"{name}.batch_size must be at least 1, got {a.batch_size}"),
        (a.exploration_noise >= 0, f"{name}.exploration_noise must be non-negative"),
        (
            all(h >= 1 for h in getattr(a, "actor_hidden", ()) + a.critic_hidden),
            "hidden layer sizes must be positive",
        ),
    ]


def _td3_checks(cfg) -> Checks:
    a = cfg.td3
    return _network_checks("td3", a) + [
        (a.policy_delay >= 1, f"td3.policy_delay must be at least 1, got {a.policy_delay}"),
        (0 <= a.discount <= 1, f"td3.discount must be in [0, 1], got {a.discount}"),
        (a.num_critics >= 1, f"td3.num_critics must be at least 1, got {a.num_critics}"),
    ]


def _ddpg_checks(cfg) -> Checks:
    a = cfg.ddpg
    return _network_checks("ddpg", a) + [
        (a.num_updates >= 1, f"ddpg.num_updates must be at least 1, got {a.num_updates}")
    ]


def _td3_sizes(cfg) -> Checks:
    """A TD3 iteration steps every env once, and its buffer takes their rows together."""
    return [
        (
            cfg.eval_every % cfg.num_envs == 0,
            f"eval_every ({cfg.eval_every}) must be a multiple of num_envs ({cfg.num_envs})",
        ),
        (cfg.buffer_size >= cfg.td3.batch_size, "buffer_size must be at least td3.batch_size"),
        (
            cfg.buffer_size % cfg.num_envs == 0 and cfg.buffer_size >= 2 * cfg.num_envs,
            f"buffer_size ({cfg.buffer_size}) must be a multiple of num_envs ({cfg.num_envs}), "
            "at least twice it",
        ),
    ]


def _ddpg_sizes(cfg) -> Checks:
    """A one-step DDPG round writes one episode tuple per env."""
    return [
        (
            cfg.num_envs <= cfg.buffer_episodes,
            f"num_envs ({cfg.num_envs}) must not exceed the episodes the buffer holds "
            f"(buffer_size / task.episode_steps = {cfg.buffer_episodes})",
        )
    ]


ALGORITHMS: dict[str, AlgorithmSpec] = {
    "td3": AlgorithmSpec(
        title="TD3",
        config_field="td3",
        config_type=td3.TD3Config,
        policies=("direct", "structured", "residual"),
        training_loop="mjx_quad.learn.loops.td3_loop:make_td3_training",
        actor=td3.policy,
        agent_checks=_td3_checks,
        size_checks=_td3_sizes,
        chunk_overshoot=lambda cfg: 0,  # it steps exactly eval_every per training chunk
    ),
    "one_step_ddpg": AlgorithmSpec(
        title="one-step DDPG",
        config_field="ddpg",
        config_type=one_step_ddpg.OneStepDDPGConfig,
        policies=("highly_structured",),
        training_loop="mjx_quad.learn.loops.ddpg_loop:make_ddpg_training",
        actor=bandit_policy,
        agent_checks=_ddpg_checks,
        size_checks=_ddpg_sizes,
        # its rounds stop once past the chunk's target: less than one more round of episodes
        chunk_overshoot=lambda cfg: cfg.num_envs * cfg.task.episode_steps - 1,
    ),
}


def algorithm_spec(name: str) -> AlgorithmSpec:
    """The row of algorithm `name`; an unknown name is a ConfigError of one sentence."""
    if name not in ALGORITHMS:
        raise ConfigError(f"unknown algorithm {name!r}: choose one of {', '.join(ALGORITHMS)}")
    return ALGORITHMS[name]


def algorithm_of(policy: str) -> str:
    """The algorithm that trains `policy` (a padded policy's: every member's); an unknown
    policy is a ConfigError of one sentence."""
    members = policy.split("+")
    for name, spec in ALGORITHMS.items():
        if all(member in spec.policies for member in members):
            return name
    raise ConfigError(f"unknown policy {policy!r}: choose one of {', '.join(POLICIES)}")
