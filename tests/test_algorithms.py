"""The table of algorithms: every choice by algorithm is a look-up of one row, and an unknown
name is one sentence."""

import dataclasses
import typing

import pytest

from mjx_quad.errors import ConfigError
from mjx_quad.learn import acting
from mjx_quad.learn.agents import td3
from mjx_quad.learn.agents.one_step_ddpg import OneStepDDPGConfig
from mjx_quad.learn.algorithms import ALGORITHMS, algorithm_of, algorithm_spec, bandit_policy
from mjx_quad.learn.config import TrainConfig
from mjx_quad.learn.loops.ddpg_loop import make_ddpg_training
from mjx_quad.learn.loops.td3_loop import make_td3_training
from mjx_quad.run.validation import validate
from mjx_quad.sim.policies import POLICIES


@pytest.mark.parametrize(
    "policy, algorithm, loop, actor",
    [
        ("direct", "td3", make_td3_training, td3.policy),
        ("structured", "td3", make_td3_training, td3.policy),
        ("highly_structured", "one_step_ddpg", make_ddpg_training, bandit_policy),
    ],
)
def test_each_policy_maps_to_its_algorithms_loop_and_actor(policy, algorithm, loop, actor):
    cfg = TrainConfig(policy=policy)
    assert cfg.algorithm == algorithm_of(policy) == algorithm
    spec = algorithm_spec(cfg.algorithm)
    assert spec.loop() is loop and spec.actor is actor
    assert acting.policy_function(cfg).__wrapped__ is actor  # acting looks it up too


def test_every_policy_is_trained_by_exactly_one_algorithm():
    trained = [policy for spec in ALGORITHMS.values() for policy in spec.policies]
    assert sorted(trained) == sorted(POLICIES)


def test_each_rows_config_is_the_train_config_field_it_names():
    hints = typing.get_type_hints(TrainConfig)
    fields = {field.name: field.default for field in dataclasses.fields(TrainConfig)}
    for spec in ALGORITHMS.values():
        assert hints[spec.config_field] is spec.config_type
        assert fields[spec.config_field] == spec.config_type()


def test_an_unknown_algorithm_is_one_sentence():
    with pytest.raises(ConfigError) as info:
        algorithm_spec("sac")
    assert str(info.value) == "unknown algorithm 'sac': choose one of td3, one_step_ddpg"


def test_an_unknown_policys_algorithm_is_the_command_lines_sentence():
    with pytest.raises(ConfigError) as from_table:
        algorithm_of("walk")
    with pytest.raises(ConfigError) as from_validation:
        validate(TrainConfig(policy="walk"))
    assert str(from_table.value) == str(from_validation.value)
    assert str(from_table.value).startswith("unknown policy 'walk': choose one of direct,")


@pytest.mark.parametrize(
    "cfg, message",
    [
        (
            TrainConfig(policy="direct", ddpg=OneStepDDPGConfig(num_updates=3)),
            "ddpg.* sets the other algorithm: policy=direct trains with TD3, whose settings are "
            "td3.*",
        ),
        (
            TrainConfig(td3=td3.TD3Config(policy_delay=3)),
            "td3.* sets the other algorithm: policy=highly_structured trains with one-step DDPG, "
            "whose settings are ddpg.*",
        ),
        (
            TrainConfig(policy="structured", num_envs=3, eval_every=5000),
            "eval_every (5000) must be a multiple of num_envs (3)",
        ),
        (
            TrainConfig(num_envs=400),  # one-step DDPG: no such rule, but its buffer's episodes
            "num_envs (400) must not exceed the episodes the buffer holds (buffer_size / "
            "task.episode_steps = 300)",
        ),
    ],
)
def test_the_rows_rules_give_the_command_lines_sentences(cfg, message):
    with pytest.raises(ConfigError) as info:
        validate(cfg)
    assert str(info.value) == message


def test_a_valid_config_is_returned_as_it_is():
    cfg = TrainConfig(policy="structured")
    assert validate(cfg) is cfg
