"""TD3's replay buffer with every observation stored once (a pytree, jittable, vmappable).

A run's `num_envs` envs write one row of `num_envs` slots per env step, always all of them, so
slot i and slot i - num_envs hold the same env one step apart. A slot keeps what its step
produced (next_obs, action, reward, terminated) and two flags: `first`, the step began an episode,
and `valid`, its physics stayed finite. The step's own observation is the previous slot's
next_obs, or, for a first step, the reset observation. The buffer is for a task whose reset
observations differ in one entry alone (`varying_index`; this package's env: v_d, as the start
pose is fixed) that stays constant within an episode, so a reset observation is rebuilt from a
stored template with that entry taken from next_obs.

Against a buffer of (obs, action, reward, next_obs, terminated): 26 fewer floats per transition
(much less memory: observations dominate a row), and the same samples.
Two things differ from skipping bad items: an invalid slot is still written (the row layout needs
it) and comes back with weight 0; after the ring wraps, the oldest row has lost its predecessor,
so it is never sampled.

A 16-bit float dtype (bfloat16) is stored as its bit pattern in uint16. XLA's CPU backend has no
native bfloat16 arithmetic and widens a bf16 array to float32 around every write, so a bf16 buffer
carried through a `scan` was copied whole at each insert (`benchmarks/buffer_writes.py`); an
integer array is updated in place on every backend, and the bits are the same.
"""

import jax
import jax.numpy as jnp
from flax import struct

from mjx_quad.learn.agents.types import Transition


@struct.dataclass
class LeanBufferState:
    """Storage, template and counters; all arrays have leading axis `capacity` except the last."""

    next_obs: jax.Array  # (capacity, obs_size)
    action: jax.Array  # (capacity, action_size)
    reward: jax.Array  # (capacity,)
    terminated: jax.Array  # (capacity,) bool
    first: jax.Array  # (capacity,) bool: this step's obs was a reset observation
    valid: jax.Array  # (capacity,) bool: this step's physics stayed finite
    reset_obs: jax.Array  # (obs_size,) float32: a reset observation; entry varying_index replaced
    position: jax.Array  # int32 slot where the next row starts (a multiple of num_envs)
    size: jax.Array  # int32 written slots, at most capacity
    num_envs: int = struct.field(pytree_node=False)
    # the one entry in which reset observations differ, constant over an episode
    varying_index: int = struct.field(pytree_node=False)
    dtype: jnp.dtype = struct.field(pytree_node=False, default=jnp.dtype(jnp.float32))
    """the floats' dtype (observations, actions, rewards), whatever array dtype stores them"""


def _storage_dtype(dtype: jnp.dtype) -> jnp.dtype:
    return jnp.dtype(jnp.uint16) if dtype.itemsize == 2 else dtype


def _encode(x: jax.Array, dtype: jnp.dtype) -> jax.Array:
    return jax.lax.bitcast_convert_type(x.astype(dtype), _storage_dtype(dtype))


def _decode(stored: jax.Array, dtype: jnp.dtype) -> jax.Array:
    return jax.lax.bitcast_convert_type(stored, dtype).astype(jnp.float32)


def init(
    capacity: int,
    num_envs: int,
    reset_obs: jax.Array,
    action_size: int,
    varying_index: int,
    dtype: jnp.dtype | None = None,
) -> LeanBufferState:
    """Empty buffer; `reset_obs` is a reset observation, whose entry `varying_index` alone
    differs between resets; `dtype` (e.g. jnp.bfloat16) is the storage dtype of observations,
    actions and rewards."""
    if capacity < 2 * num_envs or capacity % num_envs:
        raise ValueError(
            f"replay capacity ({capacity}) must be a multiple of num_envs ({num_envs}), "
            "at least two rows of it"
        )
    dtype = jnp.dtype(dtype or jnp.float32)
    stored = _storage_dtype(dtype)
    return LeanBufferState(
        next_obs=jnp.zeros((capacity, reset_obs.shape[-1]), stored),
        action=jnp.zeros((capacity, action_size), stored),
        reward=jnp.zeros((capacity,), stored),
        terminated=jnp.zeros((capacity,), bool),
        first=jnp.zeros((capacity,), bool),
        valid=jnp.zeros((capacity,), bool),
        reset_obs=jnp.asarray(reset_obs, jnp.float32),
        position=jnp.zeros((), jnp.int32),
        size=jnp.zeros((), jnp.int32),
        num_envs=num_envs,
        varying_index=varying_index,
        dtype=dtype,
    )


def capacity(state: LeanBufferState) -> int:
    """Number of slots (static)."""
    return state.reward.shape[0]


def insert(
    state: LeanBufferState,
    next_obs: jax.Array,
    action: jax.Array,
    reward: jax.Array,
    terminated: jax.Array,
    first: jax.Array,
    valid: jax.Array,
    active: jax.Array | bool = True,
) -> LeanBufferState:
    """Write one env step of all `num_envs` envs (leading axis num_envs on every argument).

    An invalid step's observation is stored as zeros: it may hold NaN, and a weight of 0 does not
    cancel a NaN in a loss. `active=False` (may be traced) leaves the buffer as it was, at the
    cost of reading one row, not of copying the buffer.
    """
    next_obs = jnp.where(valid[:, None], next_obs, 0.0)
    reward = jnp.where(valid, reward, 0.0)

    def put(buffer: jax.Array, row: jax.Array) -> jax.Array:
        start = (state.position,) + (0,) * (buffer.ndim - 1)
        if active is not True:
            row = jnp.where(active, row, jax.lax.dynamic_slice(buffer, start, row.shape))
        return jax.lax.dynamic_update_slice(buffer, row, start)

    n = jnp.where(active, state.num_envs, 0) if active is not True else state.num_envs
    return state.replace(
        next_obs=put(state.next_obs, _encode(next_obs, state.dtype)),
        action=put(state.action, _encode(action, state.dtype)),
        reward=put(state.reward, _encode(reward, state.dtype)),
        terminated=put(state.terminated, terminated),
        first=put(state.first, first),
        valid=put(state.valid, valid),
        position=(state.position + n) % capacity(state),
        size=jnp.minimum(state.size + n, capacity(state)),
    )


def sample(state: LeanBufferState, key: jax.Array, batch_size: int) -> tuple[Transition, jax.Array]:
    """`batch_size` transitions drawn uniformly, with replacement, and their weights (1.0, or 0.0
    for a step whose physics went non-finite). Floats come back as float32."""
    num_slots, n = capacity(state), state.num_envs
    full = state.size == num_slots
    oldest_row = jnp.where(full, n, 0)  # its predecessor row has been overwritten
    age = jax.random.randint(key, (batch_size,), 0, state.size - oldest_row)
    index = jnp.where(full, (state.position + oldest_row + age) % num_slots, age)

    next_obs = _decode(state.next_obs[index], state.dtype)
    previous = _decode(state.next_obs[(index - n) % num_slots], state.dtype)
    reset = jnp.broadcast_to(state.reset_obs, next_obs.shape)
    reset = reset.at[:, state.varying_index].set(next_obs[:, state.varying_index])
    obs = jnp.where(state.first[index][:, None], reset, previous)
    transition = Transition(
        obs=obs,
        action=_decode(state.action[index], state.dtype),
        reward=_decode(state.reward[index], state.dtype),
        next_obs=next_obs,
        terminated=state.terminated[index].astype(jnp.float32),
    )
    return transition, state.valid[index].astype(jnp.float32)
