"""A batched function that outer `vmap`s run once on one merged batch, not batch once more.

The env step is MJX physics, a few thousand operations in nested `scan`s and `while_loop`s. A
Table II program steps a batch of envs per run and vmaps that over runs (and over cost
functions), so JAX would batch the physics once per `vmap` level, and again on each pass of a
`while_loop`'s batching rule. `merged_vmap` makes each outer level a reshape instead: the runs'
env batches become one longer batch, and the function is traced once at that size.
"""

from collections.abc import Callable

import jax
import jax.numpy as jnp
from jax.custom_batching import custom_vmap


def _merge(x: jax.Array) -> jax.Array:
    # Explicit sizes, not -1: mjx.Data has zero-size leaves.
    return x.reshape((x.shape[0] * x.shape[1],) + x.shape[2:])


def merged_vmap(batched: Callable) -> Callable:
    """`batched` maps pytrees with a leading batch axis on every leaf to the same. The result
    computes the same, and under `jax.vmap` of size n over (n, b, ...) it calls `batched` on
    (n * b, ...): unbatched arguments are broadcast first, every output comes back batched."""

    @custom_vmap
    def merged(*args):
        return batched(*args)

    @merged.def_vmap
    def rule(axis_size: int, in_batched: list, *args):
        def full(x, is_batched):
            return x if is_batched else jnp.broadcast_to(x, (axis_size,) + jnp.shape(x))

        args = jax.tree.map(full, args, tuple(in_batched))
        # Calling `merged` itself, not `batched`, so that vmaps nested deeper merge too.
        out = merged(*jax.tree.map(_merge, args))
        out = jax.tree.map(
            lambda x: x.reshape((axis_size, x.shape[0] // axis_size) + x.shape[1:]), out
        )
        return out, jax.tree.map(lambda _: True, out)

    return merged
