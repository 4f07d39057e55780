"""brax's own training code accepts the env unchanged (through the brax Env interface)."""

import jax
import numpy as np
import pytest
from brax.training.agents.ppo import train as ppo

from mjx_quad.brax_env import BraxQuadruped
from mjx_quad.env import EnvConfig, TaskConfig


@pytest.mark.slow
def test_brax_ppo_trains_on_the_env():
    env = BraxQuadruped(EnvConfig(policy="highly_structured", task=TaskConfig(episode_steps=10)))
    assert env.observation_size == 1 and env.action_size == 16
    make_policy, params, metrics = ppo.train(
        environment=env,
        num_timesteps=80,
        episode_length=10,
        num_envs=4,
        batch_size=4,
        num_minibatches=1,
        unroll_length=5,
        num_evals=1,
        run_evals=False,  # brax's evaluator would compile the env step once more (~20 s here)
        num_updates_per_batch=1,
        seed=0,
    )
    losses = {k: float(v) for k, v in metrics.items() if k.startswith("training/")}
    assert "training/total_loss" in losses and all(np.isfinite(list(losses.values())))
    policy = make_policy(params, deterministic=True)
    action, _ = policy(jax.numpy.ones((1,)), jax.random.PRNGKey(0))
    assert action.shape == (16,)
