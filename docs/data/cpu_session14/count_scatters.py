"""How many scatter ops the lowered env step holds (the likely source of the GPU's run-to-run
differences: XLA's GPU backend sums colliding scatter-adds with atomics). From the repository
root, on any backend (lowering does not compile):

    python docs/data/cpu_session14/count_scatters.py
"""

import re
from collections import Counter

import jax
import jax.numpy as jnp

from mjx_quad.env import EnvConfig, QuadrupedEnv

for policy in ("direct", "structured", "highly_structured"):
    env = QuadrupedEnv(EnvConfig(policy=policy))
    states = jax.vmap(env.reset)(jax.random.split(jax.random.PRNGKey(0), 4))
    actions = jnp.zeros((4, env.action_size))
    text = jax.jit(jax.vmap(env.step)).lower(states, actions).as_text()
    ops = Counter(re.findall(r"stablehlo\.(scatter|sort|while)\b", text))
    print(f"{policy}: {dict(ops)} in the lowered vmap(env.step)")
