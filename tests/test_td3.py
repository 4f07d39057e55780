"""Tests of TD3 on probe environments with known values (transitions fed to `update`).

XLA compiles dominate the run time on a CPU, so the tests share a few jitted functions and one
set of shapes (obs of size 3, actions of size 2, networks 32-32).
"""

import dataclasses
import functools

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from mjx_quad.learn.agents import replay_buffer, td3
from mjx_quad.learn.agents.types import Transition

ACTION_SIZE = 2
OBS_SIZE = 3
SMALL = td3.TD3Config(actor_hidden=(32, 32), critic_hidden=(32, 32))
# Faster target networks keep the probes short; everything else is the default.
PROBE = dataclasses.replace(SMALL, tau=0.05)
GAMMA = PROBE.discount


# Test data is made with numpy: every eager jax op would cost a compile.
def _random_actions(seed: int, num: int) -> np.ndarray:
    return np.random.default_rng(seed).uniform(-1.0, 1.0, (num, ACTION_SIZE)).astype(np.float32)


def _transitions(seed, obs, reward, next_obs, terminated) -> Transition:
    """Transitions with uniform random actions; scalars are broadcast over the batch of `obs`."""
    num = obs.shape[0]

    def full(x):
        return np.broadcast_to(np.asarray(x, np.float32), (num,))

    return Transition(
        obs=np.asarray(obs, np.float32),
        action=_random_actions(seed, num),
        reward=full(reward),
        next_obs=np.asarray(next_obs, np.float32),
        terminated=full(terminated),
    )


def _train_from(state: td3.TD3State, transitions: Transition, key: jax.Array, num_updates):
    """`num_updates` PROBE updates on batches sampled from a buffer holding `transitions`.

    The update count is traced (a while loop), so long and short runs share one compile.
    """
    example = jax.tree.map(lambda x: x[0], transitions)
    buffer = replay_buffer.init(transitions.reward.shape[0], example)
    buffer = replay_buffer.insert(buffer, transitions)

    def step(i, carry):
        state, _ = carry
        sample_key, update_key = jax.random.split(jax.random.fold_in(key, i))
        batch = replay_buffer.sample(buffer, sample_key, PROBE.batch_size)
        return td3.update(state, batch, update_key, PROBE)

    metrics = {name: jnp.zeros(()) for name in ("critic_loss", "actor_loss", "q_mean")}
    return jax.lax.fori_loop(0, num_updates, step, (state, metrics))


@jax.jit
def _train(init_key: jax.Array, transitions: Transition, key: jax.Array, num_updates):
    """A fresh state after `num_updates` updates (0: the initial state)."""
    state = td3.init(init_key, OBS_SIZE, ACTION_SIZE, PROBE)
    return _train_from(state, transitions, key, num_updates)


_q_values = jax.jit(functools.partial(td3.q_values, config=PROBE))


def _q(state: td3.TD3State, obs: np.ndarray, seed: int) -> np.ndarray:
    """Q of every critic at one obs (shape (OBS_SIZE,)) for 64 random actions."""
    obs = np.broadcast_to(obs, (64, OBS_SIZE))
    return np.asarray(_q_values(state.critic_params, obs, _random_actions(seed, 64)))


# Three one-hot states whose rewards do not depend on the action:
#   RUNNING:   reward 1   -> TERMINAL, not terminated        Q = 1 + gamma
#   TERMINAL:  reward 1   -> TERMINAL, terminated            Q = 1 (100 if it bootstrapped)
#   TRUNCATED: reward 0.5 -> TERMINAL, time-limit truncated  Q = 0.5 + gamma (0.5 if it did not)
RUNNING, TERMINAL, TRUNCATED = np.eye(OBS_SIZE, dtype=np.float32)


@pytest.fixture(scope="module")
def chain_state() -> td3.TD3State:
    def repeat(obs):
        return np.broadcast_to(obs, (334, OBS_SIZE))

    parts = [
        _transitions(0, repeat(RUNNING), 1.0, repeat(TERMINAL), 0.0),
        _transitions(1, repeat(TERMINAL), 1.0, repeat(TERMINAL), 1.0),
        _transitions(2, repeat(TRUNCATED), 0.5, repeat(TERMINAL), 0.0),
    ]
    transitions = jax.tree.map(lambda *x: np.concatenate(x)[:1000], *parts)
    state, _ = _train(jax.random.key(3), transitions, jax.random.key(4), 4000)
    return state


def test_terminal_step_value_is_its_reward(chain_state):
    q = _q(chain_state, TERMINAL, 1)
    assert q.shape == (2, 64)
    np.testing.assert_allclose(q, 1.0, atol=0.05)


def test_two_step_value_is_the_discounted_sum(chain_state):
    np.testing.assert_allclose(_q(chain_state, RUNNING, 2), 1.0 + GAMMA, atol=0.05)


def test_bootstraps_through_truncation(chain_state):
    q = _q(chain_state, TRUNCATED, 3)
    np.testing.assert_allclose(q, 0.5 + GAMMA, atol=0.05)


def test_actor_finds_the_best_action():
    # One-step bandit: reward 1 - |a - a*(s)|_1 with a*(s) = (0.5 s, -0.3), s ~ U(-1, 1).
    # (A cone rather than a paraboloid: its maximum stays sharp for a small critic to find.)
    def obs(s):
        return np.concatenate([s, np.zeros((s.shape[0], OBS_SIZE - 1))], -1)

    def best(s):
        return np.concatenate([0.5 * s, np.full_like(s, -0.3)], -1)

    s = np.random.default_rng(4).uniform(-1.0, 1.0, (1000, 1))
    transitions = _transitions(5, obs(s), 0.0, obs(s), 1.0)
    reward = 1.0 - np.sum(np.abs(transitions.action - best(s)), -1)
    transitions = transitions.replace(reward=reward.astype(np.float32))
    state, metrics = _train(jax.random.key(6), transitions, jax.random.key(7), 4000)
    test_s = np.linspace(-1.0, 1.0, 21, dtype=np.float32)[:, None]
    action = jax.jit(td3.policy)(state.actor_params, obs(test_s))
    np.testing.assert_allclose(action, best(test_s), atol=0.05)
    assert metrics["actor_loss"] < -0.9  # -Q(s, pi(s)) is -1 at the optimum


def _transitions_for(seed: int) -> Transition:
    """Random transitions with random rewards and 10% terminations."""
    rng = np.random.default_rng(seed)
    obs = rng.normal(size=(1000, OBS_SIZE))
    reward = rng.normal(size=1000)
    terminated = rng.random(1000) < 0.1
    return _transitions(seed, obs, reward, np.roll(obs, 1, axis=0), terminated)


def _equal(a, b) -> bool:
    return all(jax.tree.leaves(jax.tree.map(lambda x, y: np.array_equal(x, y), a, b)))


def test_actor_and_targets_update_every_second_step():
    transitions = _transitions_for(6)
    state, _ = _train(jax.random.key(5), transitions, jax.random.key(6), 0)
    for step in range(1, 7):
        previous = state
        state, metrics = _train(jax.random.key(5), transitions, jax.random.key(6), step)
        actor_step = step % 2 == 0
        assert int(state.steps) == step
        assert not _equal(state.critic_params, previous.critic_params)
        assert _equal(state.actor_params, previous.actor_params) != actor_step
        assert _equal(state.actor_opt_state, previous.actor_opt_state) != actor_step
        assert _equal(state.target_actor_params, previous.target_actor_params) != actor_step
        assert _equal(state.target_critic_params, previous.target_critic_params) != actor_step
        # The actor loss metric is the one of the last actor step.
        assert (metrics["actor_loss"] == previous.actor_loss) != actor_step


def _batch_and_state(seed: int) -> tuple[Transition, td3.TD3State]:
    """A probe batch sampled from a filled buffer and a fresh agent (keys seed, +1, +2)."""
    transitions = _transitions_for(seed)
    example = jax.tree.map(lambda x: x[0], transitions)
    buffer = replay_buffer.insert(replay_buffer.init(1000, example), transitions)
    batch = replay_buffer.sample(buffer, jax.random.key(seed + 1), PROBE.batch_size)
    return batch, td3.init(jax.random.key(seed + 2), OBS_SIZE, ACTION_SIZE, PROBE)


@pytest.mark.slow
def test_an_explicit_actor_step_flag_matches_the_step_counter():
    """Passing the flag the counter would give (as the trainer does, unbatched) changes nothing,
    and under vmap an unbatched False leaves the actor alone for every run."""
    batch, state = _batch_and_state(21)

    @jax.jit
    def both(state, flag):
        by_counter = td3.update(state, batch, jax.random.key(24), PROBE)
        by_flag = td3.update(state, batch, jax.random.key(24), PROBE, actor_step=flag)
        return by_counter, by_flag

    for step in range(4):
        flag = jnp.asarray((step + 1) % PROBE.policy_delay == 0)
        by_counter, by_flag = both(state, flag)
        assert _equal(by_counter, by_flag)
        state = by_counter[0]

    states = jax.tree.map(lambda x: jnp.stack([x, x]), state)
    batches = jax.tree.map(lambda x: jnp.stack([x, x]), batch)
    vmapped = jax.jit(
        jax.vmap(lambda s, b: td3.update(s, b, jax.random.key(25), PROBE, actor_step=False)[0])
    )(states, batches)
    assert _equal(vmapped.actor_params, states.actor_params)
    assert not _equal(vmapped.critic_params, states.critic_params)


def test_same_key_same_result_different_key_different_result():
    transitions = _transitions_for(8)
    result = _train(jax.random.key(7), transitions, jax.random.key(9), 6)
    assert _equal(result, _train(jax.random.key(7), transitions, jax.random.key(9), 6))
    # Same init, another update key: other batches and other target policy noise.
    other = _train(jax.random.key(7), transitions, jax.random.key(10), 6)
    assert not _equal(result[0].critic_params, other[0].critic_params)


def test_vmap_over_seeds_matches_one_by_one():
    init_keys = [jax.random.key(seed) for seed in (11, 12, 13)]
    transitions = [_transitions_for(seed) for seed in (14, 15, 16)]
    train_keys = [jax.random.key(seed) for seed in (17, 18, 19)]
    states = [_train(k, t, k, 0)[0] for k, t in zip(init_keys, transitions, strict=True)]

    def stack(trees):
        return jax.tree.map(lambda *x: np.stack(x), *trees)

    train = jax.jit(jax.vmap(_train_from, in_axes=(0, 0, 0, None)))
    batched = train(stack(states), stack(transitions), jnp.stack(train_keys), 6)
    for i in range(3):
        jax.tree.map(
            functools.partial(np.testing.assert_allclose, rtol=1e-5, atol=1e-5),
            _train(init_keys[i], transitions[i], train_keys[i], 6),
            jax.tree.map(lambda x, i=i: np.asarray(x)[i], batched),
        )


def test_init_is_vmappable():
    init = functools.partial(td3.init, obs_size=OBS_SIZE, action_size=ACTION_SIZE, config=SMALL)
    states = jax.eval_shape(jax.vmap(init), jax.random.split(jax.random.key(20), 3))
    assert states.steps.shape == (3,)
    kernel = states.critic_params["params"]["ensemble"]["mlp"]["layer_0"]["kernel"]
    assert kernel.shape == (3, 2, OBS_SIZE + ACTION_SIZE, 32)


@jax.jit
def _act(actor_params: dict, key: jax.Array):
    """policy on a (2, 5) batch, policy and explore on 20 000 zero obs, random actions."""
    explore_key, random_key = jax.random.split(key)
    obs = jnp.zeros((20_000, OBS_SIZE))
    return (
        td3.policy(actor_params, jnp.ones((2, 5, OBS_SIZE))),
        td3.policy(actor_params, obs),
        td3.explore(actor_params, obs, explore_key, SMALL),
        td3.random_action(random_key, (1000, ACTION_SIZE)),
    )


def test_policy_explore_and_random_action():
    state, _ = _train(jax.random.key(21), _transitions_for(22), jax.random.key(23), 0)
    batched, mean, noisy, random = map(np.asarray, _act(state.actor_params, jax.random.key(24)))
    assert batched.shape == (2, 5, ACTION_SIZE)
    assert np.all(np.abs(noisy) <= 1.0)
    np.testing.assert_allclose(np.std(noisy - mean, axis=0), SMALL.exploration_noise, rtol=0.05)
    assert random.shape == (1000, ACTION_SIZE)
    assert np.all(np.abs(random) <= 1.0) and random.min() < -0.9 and random.max() > 0.9


def test_default_network_sizes():
    init = functools.partial(td3.init, obs_size=26, action_size=20, config=td3.TD3Config())
    state = jax.eval_shape(init, jax.random.key(18))
    actor = state.actor_params["params"]["mlp"]
    kernels = [actor[f"layer_{i}"]["kernel"].shape for i in range(3)]
    assert kernels == [(26, 400), (400, 300), (300, 20)]
    critic = state.critic_params["params"]["ensemble"]["mlp"]
    assert critic["layer_0"]["kernel"].shape == (2, 46, 400)
    assert critic["layer_2"]["kernel"].shape == (2, 300, 1)


@pytest.mark.slow
def test_weights_drop_transitions_and_none_is_the_plain_mean():
    """Two updates (a critic step, then critic + actor) on 4 transitions weighted [1, 1, 0, 0]
    equal the same updates on the first two alone; all-ones weights equal no weights."""
    config = dataclasses.replace(PROBE, policy_noise=0.0)  # the noise's shape follows the batch
    rng = np.random.default_rng(3)
    obs = rng.normal(size=(4, OBS_SIZE)).astype(np.float32)
    batch = _transitions(3, obs, rng.normal(size=4), obs[::-1].copy(), 0.0)

    @functools.partial(jax.jit, static_argnums=2)
    def two_updates(batch, weight, use_weight: bool):
        state = td3.init(jax.random.key(0), OBS_SIZE, ACTION_SIZE, config)
        for key in jax.random.split(jax.random.key(1), 2):
            state, _ = td3.update(state, batch, key, config, weight if use_weight else None)
        return state

    first_two = jax.tree.map(lambda x: x[:2], batch)
    dropped = two_updates(batch, jnp.array([1.0, 1.0, 0.0, 0.0]), True)
    alone = two_updates(first_two, jnp.ones(2), False)
    ones = two_updates(batch, jnp.ones(4), True)
    plain = two_updates(batch, jnp.ones(4), False)
    for a, b in [(dropped, alone), (ones, plain)]:
        for x, y in zip(jax.tree.leaves(a), jax.tree.leaves(b), strict=True):
            np.testing.assert_allclose(x, y, rtol=1e-5, atol=1e-6)
    # and the dropped rows did matter: without the weights the update differs
    pairs = zip(jax.tree.leaves(dropped), jax.tree.leaves(plain), strict=True)
    gaps = [np.max(np.abs(np.asarray(x, float) - np.asarray(y, float))) for x, y in pairs]
    assert max(gaps) > 1e-4
