import jax
import jax.numpy as jnp

from mjx_quad.env import EnvConfig, QuadrupedEnv
from mjx_quad.rollout import reset_batch

for policy in ["direct", "structured", "highly_structured"]:
    env = QuadrupedEnv(EnvConfig(policy=policy))
    states = jax.vmap(lambda k, env=env: reset_batch(env, k, 4))(
        jax.random.split(jax.random.key(0), 3)
    )
    actions = jax.random.uniform(jax.random.key(1), (3, 4, env.action_size), minval=-1, maxval=1)
    nested = jax.jit(jax.vmap(jax.vmap(env.step)))(states, actions)
    merged = jax.jit(jax.vmap(env.batch_step))(states, actions)
    d = jax.tree.map(
        lambda a, b: float(jnp.max(jnp.abs(a.astype(float) - b.astype(float)))) if a.size else 0.0,
        nested,
        merged,
    )
    worst = max(jax.tree.leaves(d))
    same = sum(v == 0 for v in jax.tree.leaves(d))
    print(
        policy,
        "max abs diff",
        worst,
        "identical leaves",
        same,
        "/",
        len(jax.tree.leaves(d)),
        "obs diff",
        d.obs,
    )
