"""Tests of the ring replay buffer."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from mjx_quad.learn.agents import replay_buffer


def _items(values: np.ndarray) -> dict:
    """A batch of two-leaf items whose leaves both encode `values`."""
    values = np.asarray(values, np.float32)
    return {"x": values, "y": np.stack([values, -values], axis=-1)}


EXAMPLE = {"x": jnp.zeros(()), "y": jnp.zeros((2,))}
# Jitted once each: eager calls would compile every primitive separately.
insert = jax.jit(replay_buffer.insert)
sample = jax.jit(replay_buffer.sample, static_argnums=2)


def test_samples_only_written_slots():
    state = replay_buffer.init(10, EXAMPLE)
    state = insert(state, _items([1.0, 2.0, 3.0]))
    batch = jax.tree.map(np.asarray, sample(state, jax.random.key(0), 1000))
    assert set(np.asarray(batch["x"]).tolist()) == {1.0, 2.0, 3.0}
    np.testing.assert_array_equal(batch["y"][:, 1], -batch["x"])


def test_wraps_around_and_keeps_the_last_items():
    state = replay_buffer.init(10, EXAMPLE)
    # One batch of 7, then one of 6 that crosses the end of the storage.
    state = insert(state, _items(np.arange(7)))
    state = insert(state, _items(np.arange(7, 13)))
    assert int(state.position) == 3
    assert int(state.size) == 10
    assert sorted(np.asarray(state.data["x"]).tolist()) == list(range(3, 13))
    np.testing.assert_array_equal(np.asarray(state.data["x"])[:3], [10, 11, 12])


def test_wraps_around_one_item_at_a_time():
    state = replay_buffer.init(10, EXAMPLE)
    for i in range(13):
        state = insert(state, _items([float(i)]))
    assert (int(state.position), int(state.size)) == (3, 10)
    assert sorted(np.asarray(state.data["x"]).tolist()) == list(range(3, 13))


def test_masked_insert_skips_masked_items():
    state = replay_buffer.init(10, EXAMPLE)
    state = insert(
        state, _items([1.0, 2.0, 3.0, 4.0, 5.0]), jnp.array([True, False, True, False, True])
    )
    assert (int(state.position), int(state.size)) == (3, 3)
    data = jax.tree.map(np.asarray, state.data)
    np.testing.assert_array_equal(data["x"][:4], [1.0, 3.0, 5.0, 0.0])
    np.testing.assert_array_equal(data["y"][:3, 1], [-1.0, -3.0, -5.0])

    unchanged = insert(state, _items([7.0, 8.0]), jnp.array([False, False]))
    jax.tree.map(np.testing.assert_array_equal, unchanged, state)

    state = insert(state, _items([7.0, 8.0]), jnp.array([False, True]))
    assert (int(state.position), int(state.size)) == (4, 4)
    np.testing.assert_array_equal(np.asarray(state.data["x"])[:5], [1.0, 3.0, 5.0, 8.0, 0.0])


def test_masked_insert_wraps_around():
    state = replay_buffer.init(4, EXAMPLE)
    state = insert(state, _items([1.0, 2.0, 3.0]))
    state = insert(state, _items([4.0, 5.0, 6.0]), jnp.array([True, False, True]))
    assert (int(state.position), int(state.size)) == (1, 4)
    np.testing.assert_array_equal(state.data["x"], [6.0, 2.0, 3.0, 4.0])


@pytest.mark.parametrize("dtype", [jnp.bfloat16, jnp.float16])
def test_storage_dtype_round_trips(dtype):
    example = {"x": jnp.zeros(()), "y": jnp.zeros((2,)), "count": jnp.zeros((), jnp.int32)}
    state = replay_buffer.init(5, example, dtype)
    assert state.data["x"].dtype == dtype
    assert state.data["count"].dtype == jnp.int32  # only float leaves change
    values = np.array([0.5, -1.25, 3.0], np.float32)  # exactly representable in both dtypes
    items = {**_items(values), "count": np.array([1, 2, 100_000], np.int32)}
    state = insert(state, items)
    batch = sample(state, jax.random.key(1), 50)
    assert batch["x"].dtype == jnp.float32
    assert batch["count"].dtype == jnp.int32
    for x, count in zip(np.asarray(batch["x"]), np.asarray(batch["count"]), strict=True):
        i = int(np.flatnonzero(np.asarray(values) == x)[0])
        assert count == items["count"][i]


def test_jit_and_vmap_over_independent_buffers():
    num_buffers = 3
    states = jax.vmap(lambda _: replay_buffer.init(4, EXAMPLE))(jnp.arange(num_buffers))
    items = _items(np.arange(num_buffers * 3).reshape(num_buffers, 3))
    masks = jnp.array([[True, True, True], [True, False, True], [False, False, False]])
    keys = jax.random.split(jax.random.key(2), num_buffers)

    @jax.jit
    def insert_and_sample(state, items, mask, key):
        state = replay_buffer.insert(state, items, mask)
        return state, replay_buffer.sample(state, key, 8)

    states, batches = jax.vmap(insert_and_sample)(states, items, masks, keys)
    np.testing.assert_array_equal(states.size, [3, 2, 0])
    for i in range(num_buffers):
        item, mask = jax.tree.map(lambda x, i=i: np.asarray(x)[i], (items, masks))
        key = jax.random.split(jax.random.key(2), num_buffers)[i]
        expected = insert_and_sample(replay_buffer.init(4, EXAMPLE), item, mask, key)
        batched = jax.tree.map(lambda x, i=i: np.asarray(x)[i], (states, batches))
        jax.tree.map(np.testing.assert_array_equal, expected, batched)


def test_batch_larger_than_capacity_is_refused():
    state = replay_buffer.init(2, EXAMPLE)
    with pytest.raises(ValueError, match="capacity"):
        insert(state, _items([1.0, 2.0, 3.0]))
