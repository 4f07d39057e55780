"""Tests of one-step DDPG (the paper's Algorithm 1) on a known contextual bandit."""

import functools

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from mjx_quad.learn.agents import one_step_ddpg as ddpg
from mjx_quad.learn.agents import replay_buffer
from mjx_quad.learn.agents.networks import InputScale
from mjx_quad.learn.agents.types import EpisodeTuple

# 4 actions and a 32-32 critic keep the bandit fast on a CPU; with 16 actions a small critic
# fits too few tuples to point the actor at the optimum within a few hundred episodes.
ACTION_SIZE = 4
# returns of this bandit are O(1), so the critic regresses them unscaled
SMALL = ddpg.OneStepDDPGConfig(critic_hidden=(32, 32), return_scale=1.0)
NUM_RANDOM_EPISODES = 20
V_D = InputScale(3.0, 2.0)  # v_d in [1, 5] m/s seen in [-1, 1], as the task sets it
BEST_ACTION = 0.3

CAPACITY = 300  # episode tuples the buffer keeps
EMPTY = ddpg.init_buffer(ACTION_SIZE, CAPACITY)


def _bandit_return(v_d: jax.Array, action: jax.Array) -> jax.Array:
    """R = -|a - 0.3|_1 for every v_d: a cone, whose sharp maximum a small critic can find."""
    del v_d
    return -jnp.sum(jnp.abs(action - BEST_ACTION), axis=-1)


def _run_from(state: ddpg.OneStepDDPGState, buffer, key: jax.Array, num_episodes):
    """Algorithm 1 on the bandit: per episode draw v_d, act, store (v_d, a, R), update."""

    def episode(i, carry):
        state, buffer = carry
        keys = jax.random.split(jax.random.fold_in(key, i), 4)
        v_d = jax.random.uniform(keys[0], (1,), minval=1.0, maxval=5.0)
        action = jnp.where(
            i < NUM_RANDOM_EPISODES,
            ddpg.random_action(keys[1], (ACTION_SIZE,)),
            ddpg.explore(state.actor_params, v_d, keys[2], SMALL, V_D),
        )
        item = EpisodeTuple(v_d=v_d, action=action, episode_return=_bandit_return(v_d, action))
        buffer = replay_buffer.insert(buffer, jax.tree.map(lambda x: x[None], item))
        state, _ = ddpg.update(state, buffer, keys[3], SMALL, V_D)
        return state, buffer

    # A traced episode count (a while loop) lets short and long runs share one compile.
    return jax.lax.fori_loop(0, num_episodes, episode, (state, buffer))


@jax.jit
def _run(init_key: jax.Array, buffer, key: jax.Array, num_episodes):
    """A fresh state and the buffer after `num_episodes` episodes (0: the initial state)."""
    state = ddpg.init(init_key, ACTION_SIZE, SMALL)
    return _run_from(state, buffer, key, num_episodes)


@pytest.mark.slow
def test_finds_the_optimum_of_a_bandit():
    state, buffer = _run(jax.random.key(0), EMPTY, jax.random.key(1), 400)
    assert int(buffer.size) == CAPACITY
    v_d = np.linspace(1.0, 5.0, 21, dtype=np.float32)[:, None]
    action = jax.jit(ddpg.policy, static_argnums=2)(state.actor_params, v_d, V_D)
    np.testing.assert_allclose(action, BEST_ACTION, atol=0.05)


def test_vmap_over_seeds_matches_loop():
    init_keys = [jax.random.key(seed) for seed in (2, 3, 4)]
    run_keys = [jax.random.key(seed) for seed in (5, 6, 7)]
    states = [_run(key, EMPTY, key, 0)[0] for key in init_keys]
    stacked = jax.tree.map(lambda *x: np.stack(x), *states)
    run = jax.jit(jax.vmap(_run_from, in_axes=(0, None, 0, None)))
    batched = run(stacked, EMPTY, jnp.stack(run_keys), 3)
    for i in range(3):
        jax.tree.map(
            functools.partial(np.testing.assert_allclose, rtol=1e-5, atol=1e-5),
            _run(init_keys[i], EMPTY, run_keys[i], 3),
            jax.tree.map(lambda x, i=i: np.asarray(x)[i], batched),
        )


def test_critic_regression_reduces_mse_on_a_fixed_dataset():
    num = 100
    rng = np.random.default_rng(8)
    v_d = rng.uniform(1.0, 5.0, (num, 1)).astype(np.float32)
    action = rng.uniform(0.0, 1.0, (num, ACTION_SIZE)).astype(np.float32)
    episode_return = _bandit_return(v_d, action)
    buffer = replay_buffer.insert(EMPTY, EpisodeTuple(v_d, action, episode_return))

    q_value = jax.jit(functools.partial(ddpg.q_value, config=SMALL, input_scale=V_D))

    def mse(state):
        return np.mean((q_value(state.critic_params, v_d, action) - episode_return) ** 2)

    # One episode: one more tuple of the same bandit, then one update (K critic, K actor steps).
    before, _ = _run(jax.random.key(9), buffer, jax.random.key(10), 0)
    after, buffer = _run(jax.random.key(9), buffer, jax.random.key(10), 1)
    assert int(buffer.size) == num + 1
    assert mse(after) < 0.25 * mse(before)
    assert not np.allclose(
        after.actor_params["params"]["linear"]["bias"],
        before.actor_params["params"]["linear"]["bias"],
    )


def test_default_networks():
    state = jax.eval_shape(
        functools.partial(ddpg.init, action_size=16, config=ddpg.OneStepDDPGConfig()),
        jax.random.key(4),
    )
    assert sum(x.size for x in jax.tree.leaves(state.actor_params)) == 32
    critic = state.critic_params["params"]["mlp"]
    kernels = [critic[f"layer_{i}"]["kernel"].shape for i in range(3)]
    assert kernels == [(17, 400), (400, 300), (300, 1)]
    states = jax.eval_shape(
        jax.vmap(functools.partial(ddpg.init, action_size=16, config=ddpg.OneStepDDPGConfig())),
        jax.random.split(jax.random.key(5), 3),
    )
    assert states.actor_params["params"]["linear"]["kernel"].shape == (3, 1, 16)


@jax.jit
def _act(actor_params: dict, key: jax.Array):
    """policy on a (2, 3) batch and on one v_d, explore twice (the second with zero params)."""
    explore_key, random_key = jax.random.split(key)
    v_d = jnp.full((20_000, 1), 3.0)
    zero_actor = jax.tree.map(jnp.zeros_like, actor_params)
    return (
        ddpg.policy(actor_params, jnp.full((2, 3, 1), 3.0), V_D),
        ddpg.policy(actor_params, jnp.array([3.0]), V_D),
        ddpg.explore(actor_params, v_d, explore_key, SMALL, V_D),
        ddpg.explore(zero_actor, v_d, explore_key, SMALL, V_D),
        ddpg.random_action(random_key, (1000, 16)),
    )


def test_policy_explore_and_random_action():
    state, _ = _run(jax.random.key(6), EMPTY, jax.random.key(6), 0)
    batched, single, clipped, noisy, random = map(
        np.asarray, _act(state.actor_params, jax.random.key(7))
    )
    assert batched.shape == (2, 3, ACTION_SIZE)
    assert np.all((batched > 0.0) & (batched < 1.0))
    np.testing.assert_allclose(batched[0, 0], single)
    # With zero parameters pi(v_d) = 0.5, away from the clip bounds: the noise is N(0, 0.1).
    np.testing.assert_allclose(noisy.mean(axis=0), 0.5, atol=0.005)
    np.testing.assert_allclose(noisy.std(axis=0), SMALL.exploration_noise, rtol=0.05)
    assert np.all((clipped >= 0.0) & (clipped <= 1.0))
    assert np.any(clipped == 0.0) or np.any(clipped == 1.0)  # pi(3) saturates at this init
    assert random.shape == (1000, 16)
    assert np.all((random >= 0.0) & (random < 1.0))
    np.testing.assert_allclose(random.mean(), 0.5, atol=0.02)
