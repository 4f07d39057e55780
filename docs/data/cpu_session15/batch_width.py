"""Ten random-action episodes stepped alone (batch 10) and as the active half of a batch of 20."""

import jax
import jax.numpy as jnp
import numpy as np

from mjx_quad.env import EnvConfig, QuadrupedEnv
from mjx_quad.robot import PhysicsConfig
from mjx_quad.rollout import reset_batch, run_episodes

env = QuadrupedEnv(
    EnvConfig(policy="highly_structured", physics=PhysicsConfig(physics_dt=0.005, substeps=2))
)
a = reset_batch(env, jax.random.PRNGKey(0), 10, True)
b = reset_batch(env, jax.random.PRNGKey(1), 10, True)
act = jax.random.uniform(jax.random.PRNGKey(2), (10, env.action_size))
one = jax.jit(lambda s: run_episodes(env, s, lambda _: act)[1])
both = jax.jit(
    lambda s: run_episodes(
        env,
        s,
        lambda _: jnp.concatenate([act, act]),
        active=jnp.concatenate([jnp.ones(10, bool), jnp.zeros(10, bool)]),
    )[1]
)
r1 = one(a)
r2 = both(jax.tree.map(lambda x, y: jnp.concatenate([x, y]), a, b))
print("returns alone ", np.asarray(r1.episode_return))
print("returns in 20", np.asarray(r2.episode_return[:10]))
print("lengths", np.asarray(r1.length), np.asarray(r2.length[:10]))
