import jax
import jax.numpy as jnp

from mjx_quad.env import EnvConfig, QuadrupedEnv
from mjx_quad.rollout import reset_batch

env = QuadrupedEnv(EnvConfig(policy="direct"))
states = jax.vmap(lambda k: reset_batch(env, k, 4))(jax.random.split(jax.random.key(0), 3))
actions = jax.random.uniform(jax.random.key(1), (30, 3, 4, env.action_size), minval=-1, maxval=1)


def roll(step):
    def f(s, a):
        return step(s, a), None

    return jax.jit(lambda s, a: jax.lax.scan(f, s, a)[0])


nested = roll(jax.vmap(jax.vmap(env.step)))(states, actions)
merged = roll(jax.vmap(env.batch_step))(states, actions)
d = jax.tree.map(
    lambda a, b: float(jnp.max(jnp.abs(a.astype(float) - b.astype(float)))) if a.size else 0.0,
    nested,
    merged,
)
print("scan of 30: max abs diff", max(jax.tree.leaves(d)), "qpos", d.data.qpos)
n1 = jax.jit(jax.vmap(jax.vmap(env.step)))(states, actions[0])
m1 = jax.jit(jax.vmap(env.batch_step))(states, actions[0])
print(
    "one step:",
    max(
        jax.tree.leaves(
            jax.tree.map(
                lambda a, b: (
                    float(jnp.max(jnp.abs(a.astype(float) - b.astype(float)))) if a.size else 0.0
                ),
                n1,
                m1,
            )
        )
    ),
)
