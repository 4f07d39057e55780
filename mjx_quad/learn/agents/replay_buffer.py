"""Ring replay buffer whose whole state is a pytree of arrays (jittable, vmappable)."""

from typing import Any

import jax
import jax.numpy as jnp
from flax import struct


@struct.dataclass
class ReplayBufferState:
    """Storage and counters of a ring buffer."""

    data: Any
    """pytree of arrays, each with leading axis `capacity`"""
    position: jax.Array
    """int32 slot the next item is written to"""
    size: jax.Array
    """int32 number of written slots, at most `capacity`"""


def capacity(state: ReplayBufferState) -> int:
    """Number of slots (static: the leading axis of the storage)."""
    return jax.tree.leaves(state.data)[0].shape[0]


def _is_float(x: Any) -> bool:
    return jnp.issubdtype(x.dtype, jnp.floating)


def init(capacity: int, example: Any, dtype: Any = None) -> ReplayBufferState:
    """Empty buffer for items shaped like `example` (one item, arrays or ShapeDtypeStructs).

    `dtype`, if given, is the storage dtype of the floating leaves (e.g. jnp.bfloat16 to save
    memory); integer and boolean leaves keep theirs.
    """

    def storage(x: Any) -> jax.Array:
        leaf_dtype = dtype if dtype is not None and _is_float(x) else x.dtype
        return jnp.zeros((capacity, *x.shape), leaf_dtype)

    return ReplayBufferState(
        data=jax.tree.map(storage, example),
        position=jnp.zeros((), jnp.int32),
        size=jnp.zeros((), jnp.int32),
    )


def insert(
    state: ReplayBufferState, items: Any, mask: jax.Array | None = None
) -> ReplayBufferState:
    """Write a batch of items (leading axis B <= capacity), overwriting the oldest slots.

    `mask` (bool, shape (B,)) selects the items to write; the others are skipped and do not
    advance the position.
    """
    num_slots = capacity(state)
    batch_size = jax.tree.leaves(items)[0].shape[0]
    if batch_size > num_slots:  # static shapes: slots would be written twice in one scatter
        raise ValueError(f"batch of {batch_size} items does not fit a capacity of {num_slots}")
    if mask is None:
        mask = jnp.ones((batch_size,), bool)
    # The k-th kept item goes to position + k; skipped items get an out-of-range index.
    offsets = jnp.cumsum(mask) - 1
    indices = jnp.where(mask, (state.position + offsets) % num_slots, num_slots)
    data = jax.tree.map(
        lambda buffer, x: buffer.at[indices].set(x.astype(buffer.dtype), mode="drop"),
        state.data,
        items,
    )
    num_written = jnp.sum(mask, dtype=jnp.int32)
    return ReplayBufferState(
        data=data,
        position=(state.position + num_written) % num_slots,
        size=jnp.minimum(state.size + num_written, num_slots),
    )


def sample(state: ReplayBufferState, key: jax.Array, batch_size: int) -> Any:
    """Draw `batch_size` items uniformly, with replacement, from the written slots.

    Floating leaves come back as float32. An empty buffer returns slot 0 (zeros).
    """
    indices = jax.random.randint(key, (batch_size,), 0, state.size)

    def take(buffer: jax.Array) -> jax.Array:
        x = buffer[indices]
        return x.astype(jnp.float32) if _is_float(x) else x

    return jax.tree.map(take, state.data)
