"""The lean TD3 buffer gives back exactly the transitions a plain (obs, next_obs) buffer holds."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from mjx_quad.learn.agents import lean_buffer

NUM_ENVS, OBS_SIZE, ACTION_SIZE = 3, 5, 2
CAPACITY = 8 * NUM_ENVS
RESET_TEMPLATE = np.array([0.0, 0.5, -1.0, 2.0, 0.25], np.float32)
V_D_ENTRY = 0  # the entry in which reset observations differ

insert = jax.jit(lean_buffer.insert)
sample = jax.jit(lean_buffer.sample, static_argnums=2)


def _stream(num_steps: int, seed: int = 0):
    """Envs with random episode lengths, as TD3 sees them: the reset obs is the template with
    v_d in entry 0, and v_d stays constant within an episode. Yields one row per step: the
    lean buffer's arguments and the plain transitions (obs, action, reward, next_obs, term)."""
    rng = np.random.default_rng(seed)

    def reset():
        obs = RESET_TEMPLATE.copy()
        obs[0] = rng.uniform(1.0, 5.0)
        return obs

    obs = np.stack([reset() for _ in range(NUM_ENVS)])
    steps = np.zeros(NUM_ENVS, int)
    for _ in range(num_steps):
        action = rng.uniform(-1, 1, (NUM_ENVS, ACTION_SIZE)).astype(np.float32)
        reward = rng.normal(size=NUM_ENVS).astype(np.float32)
        next_obs = rng.normal(size=(NUM_ENVS, OBS_SIZE)).astype(np.float32)
        next_obs[:, 0] = obs[:, 0]
        terminated = rng.random(NUM_ENVS) < 0.2
        truncated = ~terminated & (rng.random(NUM_ENVS) < 0.1)
        valid = rng.random(NUM_ENVS) > 0.1
        terminated |= ~valid  # a non-finite step ends its episode, as in the env
        row = dict(
            next_obs=next_obs,
            action=action,
            reward=reward,
            terminated=terminated,
            first=steps == 0,
            valid=valid,
        )
        plain = [
            (obs[e].copy(), action[e], reward[e], next_obs[e], float(terminated[e]), valid[e])
            for e in range(NUM_ENVS)
        ]
        yield row, plain
        done = terminated | truncated
        steps = np.where(done, 0, steps + 1)
        obs = np.where(done[:, None], np.stack([reset() for _ in range(NUM_ENVS)]), next_obs)


def _fill(num_steps: int):
    state = lean_buffer.init(
        CAPACITY, NUM_ENVS, jnp.asarray(RESET_TEMPLATE), ACTION_SIZE, V_D_ENTRY
    )
    written = []
    for row, plain in _stream(num_steps):
        state = insert(state, **row)
        written += plain
    return state, written


@pytest.mark.parametrize("num_steps", [5, 13])  # before and after the ring wraps (8 rows)
def test_samples_are_the_plain_buffers_transitions(num_steps):
    state, written = _fill(num_steps)
    kept = written[-CAPACITY:]
    if num_steps > CAPACITY // NUM_ENVS:
        kept = kept[NUM_ENVS:]  # the oldest row lost its predecessor: never sampled
    by_action = {tuple(t[1].tolist()): t for t in kept}

    batch, weight = sample(state, jax.random.key(0), 4000)
    batch, weight = jax.tree.map(np.asarray, (batch, weight))
    seen = set()
    for i in range(4000):
        key = tuple(batch.action[i].tolist())
        obs, _, reward, next_obs, terminated, valid = by_action[key]  # KeyError: not kept
        np.testing.assert_array_equal(batch.obs[i], obs)
        assert batch.terminated[i] == terminated and weight[i] == float(valid)
        if valid:
            np.testing.assert_array_equal(batch.next_obs[i], next_obs)
            assert batch.reward[i] == reward
        else:  # a non-finite step is kept as zeros (a NaN times weight 0 is still NaN)
            assert not np.any(batch.next_obs[i]) and batch.reward[i] == 0
        seen.add(key)
    assert seen == set(by_action)  # every kept transition can be drawn


def test_capacity_must_hold_whole_rows():
    with pytest.raises(ValueError, match=r"capacity \(10\) must be a multiple of num_envs"):
        lean_buffer.init(10, NUM_ENVS, jnp.asarray(RESET_TEMPLATE), ACTION_SIZE, V_D_ENTRY)
    with pytest.raises(ValueError, match="at least two rows"):  # one row has no predecessor
        lean_buffer.init(NUM_ENVS, NUM_ENVS, jnp.asarray(RESET_TEMPLATE), ACTION_SIZE, V_D_ENTRY)


def test_bfloat16_storage_halves_the_bytes():
    f32 = lean_buffer.init(CAPACITY, NUM_ENVS, jnp.asarray(RESET_TEMPLATE), ACTION_SIZE, V_D_ENTRY)
    bf16 = lean_buffer.init(
        CAPACITY, NUM_ENVS, jnp.asarray(RESET_TEMPLATE), ACTION_SIZE, V_D_ENTRY, jnp.bfloat16
    )
    assert bf16.dtype == jnp.bfloat16 and bf16.terminated.dtype == jnp.bool_
    assert bf16.next_obs.nbytes * 2 == f32.next_obs.nbytes


def test_bfloat16_storage_is_written_in_place_on_the_cpu():
    """XLA's CPU backend widens bf16 arrays to f32 around a write; inside a scan that copied the
    whole buffer at every insert. Stored as uint16 bits, no f32 array of its size is compiled."""
    buffer = lean_buffer.init(
        CAPACITY, NUM_ENVS, jnp.asarray(RESET_TEMPLATE), ACTION_SIZE, V_D_ENTRY, jnp.bfloat16
    )
    step = (
        jnp.ones((NUM_ENVS, OBS_SIZE)),
        jnp.ones((NUM_ENVS, ACTION_SIZE)),
        jnp.ones(NUM_ENVS),
        jnp.zeros(NUM_ENVS, bool),
        jnp.zeros(NUM_ENVS, bool),
        jnp.ones(NUM_ENVS, bool),
    )

    def inserts(buffer):
        return jax.lax.scan(lambda b, _: (lean_buffer.insert(b, *step), None), buffer, None, 5)[0]

    hlo = jax.jit(inserts).lower(buffer).compile().as_text()
    assert f"f32[{CAPACITY},{OBS_SIZE}]" not in hlo
    filled = inserts(buffer)
    batch, _ = lean_buffer.sample(filled, jax.random.key(0), 4)
    assert batch.next_obs.dtype == jnp.float32
    np.testing.assert_array_equal(batch.next_obs, 1.0)
