"""Choosing between two pytrees under a flag that may be traced, as vmapped runs need.

Under `jax.vmap` a per-run flag is batched, so a `lax.cond` on it computes both branches anyway;
a leafwise `where` says so plainly. A Python `True` (a gate the program does not need, such as
TD3's random phase when there is none) adds no operation at all.
"""

import jax
import jax.numpy as jnp


def keep_if(flag: jax.Array | bool, new, old):
    """`new` where `flag` (a scalar, or a Python True: no operation), else `old`, leaf by leaf."""
    if flag is True:
        return new
    return jax.tree.map(lambda n, o: jnp.where(flag, n, o), new, old)
