"""Skipping work under a flag that may be traced, as vmapped runs need.

Under `jax.vmap` a per-run flag is batched, so a `lax.cond` on it computes both branches anyway.
A flag shared by all runs (from an unbatched input, such as the chunk index) keeps a `lax.cond`
real: `apply_if` skips the work. A Python `True` (a gate the program does not need, such as
TD3's random phase when there is none) adds no operation at all.
"""

from collections.abc import Callable

import jax


def apply_if(flag: jax.Array | bool, f: Callable, x):
    """`f(x)` where `flag` (a scalar, or a Python True: no condition), else `x` unchanged.

    A `lax.cond`: it skips `f` only where `flag` is unbatched; a batched one computes `f`.
    """
    if flag is True:
        return f(x)
    return jax.lax.cond(flag, f, lambda x: x, x)
