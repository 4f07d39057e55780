"""The quadruped behind brax's `Env` interface (`mjx_quad.interop.brax_env`): sizes, the action
mapping and the state it hands brax. brax's own trainers run on it in
tests/test_brax_baselines.py."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from mjx_quad.interop.brax_env import BraxQuadruped
from mjx_quad.sim.env import EnvConfig, QuadrupedEnv, TaskConfig


@pytest.mark.slow  # compiles the env step twice
def test_the_highly_structured_policy_takes_brax_actions_in_minus_one_to_one():
    config = EnvConfig(policy="highly_structured", task=TaskConfig(episode_steps=10))
    env, inner = BraxQuadruped(config), QuadrupedEnv(config)
    assert env.observation_size == 1 and env.action_size == 16 and env.backend == "mjx"
    key = jax.random.PRNGKey(3)
    state = env.reset(key)
    assert state.obs.shape == (1,) and float(state.done) == 0.0
    u = jnp.linspace(-1.0, 1.0, 16)
    stepped = jax.jit(env.step)(state, u)
    expected = jax.jit(inner.step)(inner.reset(key), 0.5 * (u + 1.0))
    np.testing.assert_allclose(stepped.reward, expected.reward, rtol=1e-6)
    np.testing.assert_allclose(stepped.pipeline_state.data.qpos, expected.data.qpos, rtol=1e-6)
    np.testing.assert_allclose(stepped.obs, inner.actor_input(expected.obs))
    assert set(expected.metrics) <= set(stepped.metrics) and "truncation" in stepped.info
