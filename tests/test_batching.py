"""`batching.merged_vmap`: the same values as nested vmaps, with the inner function traced once
on the merged batch."""

import jax
import jax.numpy as jnp
import numpy as np

from mjx_quad.batching import merged_vmap


def _recording(shapes: list):
    """A batched toy step (a scan and a while_loop inside, like the physics) that records the
    batch size of every trace."""

    def one(state, action):
        def body(x, _):
            return jnp.tanh(x + action["push"]) * state["gain"], None

        x = jax.lax.scan(body, state["x"], None, length=3)[0]
        n = jax.lax.while_loop(lambda c: c[0] < 4, lambda c: (c[0] + 1, c[1] * 0.5), (0, x))[1]
        return {"x": n, "gain": state["gain"], "empty": state["empty"]}

    def batched(state, action):
        shapes.append(state["x"].shape[0])
        return jax.vmap(one)(state, action)

    return one, batched


def _tree(key, *lead):
    k1, k2, k3 = jax.random.split(key, 3)
    state = {
        "x": jax.random.normal(k1, (*lead, 5)),
        "gain": jax.random.uniform(k2, lead),
        "empty": jnp.zeros((*lead, 0)),
    }
    return state, {"push": jax.random.normal(k3, (*lead, 5))}


def test_outer_vmaps_trace_the_inner_function_once_on_the_merged_batch():
    shapes = []
    one, batched = _recording(shapes)
    step = merged_vmap(jax.jit(batched))
    state, action = _tree(jax.random.key(0), 2, 3, 4)  # cost functions x runs x envs
    got = jax.jit(jax.vmap(jax.vmap(step)))(state, action)
    want = jax.vmap(jax.vmap(jax.vmap(one)))(state, action)
    assert shapes[-1] == 2 * 3 * 4
    assert 4 not in shapes[1:]  # only custom_vmap's own first trace sees the per-run batch
    jax.tree.map(np.testing.assert_allclose, got, want)
    assert jax.tree.map(jnp.shape, got) == jax.tree.map(jnp.shape, state)


def test_unbatched_arguments_are_broadcast_and_every_output_is_batched():
    shapes = []
    one, batched = _recording(shapes)
    step = merged_vmap(batched)
    state, _ = _tree(jax.random.key(1), 3, 4)
    _, action = _tree(jax.random.key(2), 4)  # one action batch shared by the 3 runs
    got = jax.vmap(step, in_axes=(0, None))(state, action)
    want = jax.vmap(jax.vmap(one), in_axes=(0, None))(state, action)
    jax.tree.map(np.testing.assert_allclose, got, want)
    assert shapes[-1] == 12


def test_without_a_vmap_it_is_the_batched_function():
    one, batched = _recording([])
    state, action = _tree(jax.random.key(3), 4)
    got = jax.jit(merged_vmap(batched))(state, action)
    jax.tree.map(np.testing.assert_array_equal, got, jax.vmap(one)(state, action))
