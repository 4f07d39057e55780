"""Choosing between two pytrees under a flag that may be traced, as vmapped runs need.

Under `jax.vmap` a per-run flag is batched, so a `lax.cond` on it computes both branches anyway;
a leafwise `where` (`keep_if`) says so plainly. A flag shared by all runs (from an unbatched
input, such as the chunk index) keeps a `lax.cond` real: `apply_if` skips the work. A Python
`True` (a gate the program does not need, such as TD3's random phase when there is none) adds
no operation at all.
"""

from collections.abc import Callable

import jax
import jax.numpy as jnp


def keep_if(flag: jax.Array | bool, new, old):
    """`new` where `flag` (a scalar, or a Python True: no operation), else `old`, leaf by leaf."""
    if flag is True:
        return new
    return jax.tree.map(lambda n, o: jnp.where(flag, n, o), new, old)


def apply_if(flag: jax.Array | bool, f: Callable, x):
    """`f(x)` where `flag` (a scalar, or a Python True: no condition), else `x` unchanged.

    A `lax.cond`: it skips `f` only where `flag` is unbatched; a batched one computes `f`.
    """
    if flag is True:
        return f(x)
    return jax.lax.cond(flag, f, lambda x: x, x)
