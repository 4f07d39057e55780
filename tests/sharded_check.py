"""Run by tests/test_sharding.py in a fresh process with 8 forced CPU devices.

Trains a tiny TD3 run (4 seeds x 2 envs: a 4 x 2 mesh of seeds and envs) one chunk, sharded over
all devices and on one device, and prints the largest difference of the results as JSON.
"""

import json

import jax
import numpy as np

from mjx_quad.config import AgentConfig, TrainConfig
from mjx_quad.env import TaskConfig
from mjx_quad.sharding import devices_used, train_state_sharding
from mjx_quad.trainer import make_train

cfg = TrainConfig(
    policy="structured",
    seeds=4,
    total_steps=40,
    eval_every=40,
    num_envs=2,
    eval_episodes=2,
    random_steps=20,
    buffer_size=100,
    agent=AgentConfig(actor_hidden=(16,), critic_hidden=(16,), batch_size=8),
    task=TaskConfig(episode_steps=15),
    progress=False,
)
training = make_train(cfg)
keys = jax.random.split(jax.random.PRNGKey(0), cfg.seeds)
init = jax.vmap(training.init)
chunk = jax.vmap(training.run_chunk)
plain = jax.jit(chunk)(jax.jit(init)(keys))

shardings = train_state_sharding(jax.eval_shape(init, keys), cfg.num_envs)
state = jax.jit(init, out_shardings=shardings)(keys)
sharded = jax.jit(chunk, in_shardings=(shardings,), out_shardings=shardings)(state)


def largest_difference(a, b) -> float:
    return max(
        float(np.max(np.abs(np.asarray(x, float) - np.asarray(y, float)), initial=0.0))
        for x, y in zip(jax.tree.leaves(a), jax.tree.leaves(b), strict=True)
    )


p, q = plain.progress, sharded.progress
obs_sharding = sharded.env_state.obs.sharding
print(
    json.dumps(
        {
            "devices": jax.device_count(),
            "devices_used": devices_used(shardings),
            "obs_spec": str(obs_sharding.spec),
            "obs_devices": len(obs_sharding.device_set),
            "counts_diff": largest_difference(
                (p.env_steps, p.episodes, p.evaluations, p.eval_steps, p.nonfinite_events),
                (q.env_steps, q.episodes, q.evaluations, q.eval_steps, q.nonfinite_events),
            ),
            "train_return_diff": largest_difference(p.train_returns, q.train_returns),
            "param_diff": largest_difference(plain.agent, sharded.agent),
            "eval_return_relative_diff": float(
                np.max(np.abs(p.eval_returns - q.eval_returns) / (1.0 + np.abs(p.eval_returns)))
            ),
            "buffer_size": np.asarray(sharded.buffer.size).tolist(),
        }
    )
)
