"""The planner's gaits (`task.gait`): each leg's phase relation, the foot targets that follow,
and the config's checks."""

import dataclasses

import jax.numpy as jnp
import numpy as np
import pytest

from mjx_quad.errors import ConfigError
from mjx_quad.learn.config import TrainConfig
from mjx_quad.run.validation import validate
from mjx_quad.sim.controllers import planner
from mjx_quad.sim.env import TaskConfig
from mjx_quad.sim.policies import decode_highly_structured, get_policy

FL, FR, BL, BR = range(4)
# gait -> (pairs in phase, pairs half a stride apart)
RELATIONS = {
    "trot": ([(FL, BR), (FR, BL)], [(FL, FR), (BL, BR)]),
    "pace": ([(FL, BL), (FR, BR)], [(FL, FR)]),
    "bound": ([(FL, FR), (BL, BR)], [(FL, BL)]),
    "pronk": ([(FL, FR), (FL, BL), (FL, BR)], []),
}


@pytest.mark.parametrize("gait", list(planner.GAITS))
def test_each_gait_sets_its_legs_in_phase_or_half_a_stride_apart(gait):
    same, opposite = RELATIONS[gait]
    for phase in np.linspace(0.0, 0.95, 7):
        legs = np.asarray(planner.leg_phases(jnp.float32(phase), planner.GAITS[gait]))
        for a, b in same:
            assert legs[a] == pytest.approx(legs[b])
        for a, b in opposite:
            assert np.mod(legs[a] - legs[b], 1.0) == pytest.approx(0.5)


@pytest.mark.parametrize("gait", list(planner.GAITS))
def test_legs_in_phase_get_the_same_foot_targets(gait):
    params = planner.decode(jnp.asarray(planner.reference_action()), jnp.float32(3.0))
    position, velocity = planner.foot_targets(params, jnp.float32(0.3), planner.GAITS[gait])
    for a, b in RELATIONS[gait][0]:
        np.testing.assert_allclose(position[a], position[b])
        np.testing.assert_allclose(velocity[a], velocity[b])
    # half a stride apart, one leg is in stance while the other swings
    for a, b in RELATIONS[gait][1]:
        assert not np.allclose(position[a], position[b])


def test_the_trot_is_the_default_of_the_decoder_and_the_task():
    action, v_d, phase = jnp.asarray(planner.reference_action()), jnp.float32(2.0), jnp.float32(0.6)
    q, qd = jnp.zeros(8), jnp.zeros(8)
    default, _ = decode_highly_structured(action, v_d, phase)
    trot, _ = decode_highly_structured(action, v_d, phase, gait="trot")
    np.testing.assert_array_equal(default(q, qd), trot(q, qd))
    pace, _ = decode_highly_structured(action, v_d, phase, gait="pace")
    assert not np.allclose(pace(q, qd), trot(q, qd))
    assert TaskConfig().gait == "trot"


def test_an_unknown_gait_or_a_gait_for_a_td3_policy_is_one_sentence():
    with pytest.raises(
        ConfigError, match="task.gait must be one of trot, pace, bound, pronk, learned"
    ):
        validate(TrainConfig(task=TaskConfig(gait="gallop")))
    with pytest.raises(
        ConfigError, match="only the highly structured and residual policies take one"
    ):
        validate(TrainConfig(policy="direct", task=TaskConfig(gait="pace")))
    validate(dataclasses.replace(TrainConfig(), task=TaskConfig(gait="bound")))


@pytest.mark.parametrize("gait", list(planner.GAITS))
def test_a_learned_gait_with_a_gaits_offsets_is_that_gait(gait):
    """The learned gait's three extra actions are FR, BL and BR's offsets from FL."""
    action, v_d, phase = jnp.asarray(planner.reference_action()), jnp.float32(3.0), jnp.float32(0.2)
    q, qd = jnp.linspace(-0.5, 0.5, 8), jnp.linspace(1.0, -1.0, 8)
    offsets = planner.GAITS[gait]
    assert offsets[0] == 0.0
    learned_action = jnp.concatenate([action, jnp.asarray(offsets[1:])])
    fixed, fixed_period = decode_highly_structured(action, v_d, phase, gait=gait)
    learned, learned_period = decode_highly_structured(learned_action, v_d, phase, gait="learned")
    np.testing.assert_allclose(learned(q, qd), fixed(q, qd), rtol=1e-6)
    assert learned_period == fixed_period


def test_the_learned_gait_adds_three_actions_in_both_envs():
    from mjx_quad.interop.gym_env import PlanarQuadrupedEnv
    from mjx_quad.sim.env import EnvConfig, QuadrupedEnv

    task = TaskConfig(gait="learned")
    assert QuadrupedEnv(EnvConfig(policy="highly_structured", task=task)).action_size == 19
    gym_env = PlanarQuadrupedEnv(policy="highly_structured", task=task)
    assert gym_env.action_space.shape == (19,)
    assert get_policy("highly_structured", "trot").action_size == 16
    assert get_policy("structured", "learned").action_size == 20  # no planner, no offsets
    with pytest.raises(ValueError, match="unknown gait 'gallop'"):
        get_policy("highly_structured", "gallop")
    validate(TrainConfig(task=task))
