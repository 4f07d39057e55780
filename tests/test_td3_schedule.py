"""TD3's schedule (`TD3Schedule`): when the actor steps, and when learning starts, from the
config alone."""

import dataclasses

import numpy as np
import pytest

from mjx_quad.learn.agents.td3 import TD3Config
from mjx_quad.learn.config import TrainConfig
from mjx_quad.learn.make_train import TD3Schedule, make_train


@pytest.mark.parametrize(
    "num_envs, updates_per_step, random_steps, policy_delay, eval_every",
    [
        (1, 1.0, 7, 2, 10),
        (1, 1.0, 0, 2, 10),
        (2, 1.0, 40, 2, 40),
        (3, 1.0, 10, 2, 24),
        (2, 0.5, 9, 3, 36),
        (4, 1.5, 13, 4, 40),
        (1, 2.0, 0, 1, 5),
    ],
)
def test_actor_step_flags_match_a_step_counter(
    num_envs, updates_per_step, random_steps, policy_delay, eval_every
):
    """The shared flags equal what each run's own counter (td3.update's default) would say."""
    cfg = TrainConfig(
        num_envs=num_envs,
        updates_per_step=updates_per_step,
        random_steps=random_steps,
        eval_every=eval_every,
        td3=TD3Config(policy_delay=policy_delay),
    )
    period = TD3Schedule.from_config(cfg).actor_step_period
    assert period is not None
    steps = 0
    for iteration in range(3 * eval_every // num_envs):  # three chunks
        if (iteration + 1) * num_envs < random_steps:
            continue  # the random phase: no updates
        expected = []
        for _ in range(max(1, round(updates_per_step * num_envs))):
            steps += 1
            expected.append(steps % policy_delay == 0)
        position = (iteration % (eval_every // num_envs)) % period
        np.testing.assert_array_equal(
            TD3Schedule.from_config(cfg).actor_step_flags(position), expected
        )


@pytest.mark.parametrize(
    "num_envs, random_steps, eval_every, expected",
    [(20, 10_000, 5000, 2), (1, 10_000, 5000, 2), (2, 40, 40, 1), (2, 43, 40, 2), (4, 0, 40, 0)],
)
def test_updating_from_chunk_is_the_first_chunk_whose_every_step_updates(
    num_envs, random_steps, eval_every, expected
):
    cfg = TrainConfig(
        policy="structured", num_envs=num_envs, random_steps=random_steps, eval_every=eval_every
    )
    iterations = eval_every // num_envs
    # an iteration updates once the env steps counted after it reach random_steps
    first = next(
        chunk
        for chunk in range(10)
        if all((chunk * iterations + i + 1) * num_envs >= random_steps for i in range(iterations))
    )
    assert TD3Schedule.from_config(cfg).updating_from_chunk == first == expected
    assert make_train(dataclasses.replace(cfg, policy="highly_structured")).updating_from_chunk == 0


def test_a_chunk_that_breaks_the_pattern_falls_back_to_the_counter():
    # 1 update per iteration, delay 2, 5 iterations per chunk: the pattern does not repeat
    assert TD3Schedule.from_config(TrainConfig(num_envs=1, eval_every=5)).actor_step_period is None
