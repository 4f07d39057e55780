"""The jitted training loop: one compile, determinism, vmap == one by one, both algorithms."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from mjx_quad.learn.agents import lean_buffer
from mjx_quad.learn.agents.one_step_ddpg import OneStepDDPGConfig
from mjx_quad.learn.agents.td3 import TD3Config
from mjx_quad.learn.config import TrainConfig
from mjx_quad.learn.make_train import make_train, seed_keys
from mjx_quad.sim.env import TaskConfig

pytestmark = pytest.mark.slow  # every test here compiles a whole training program or rollout

TINY_TASK = TaskConfig(episode_steps=30)


def ddpg_config(**overrides) -> TrainConfig:
    base = dict(
        policy="highly_structured",
        total_steps=240,
        eval_every=120,
        num_envs=2,
        eval_episodes=2,
        random_steps=60,
        buffer_size=300,
        ddpg=OneStepDDPGConfig(critic_hidden=(16, 16), batch_size=8, num_updates=3),
        task=TINY_TASK,
        progress=False,
    )
    base.update(overrides)
    return TrainConfig(**base)


@pytest.fixture(scope="module")
def ddpg():
    """A tiny one-step DDPG run, its vmapped chunk compiled once, and a trace counter."""
    training = make_train(ddpg_config())
    traces = {"chunk": 0}

    def counted_chunk(state, i):
        traces["chunk"] += 1
        return training.run_chunk(state, i)

    init = jax.jit(jax.vmap(training.init))
    chunk = jax.jit(jax.vmap(counted_chunk, in_axes=(0, None)))
    return training, init, chunk, traces


def vmapped(training):
    """The jitted init and chunk of runs vmapped over keys, the chunk index shared."""
    return jax.jit(jax.vmap(training.init)), jax.jit(training.vmapped_chunk)


def keys(*seeds):
    return jnp.stack([jax.random.PRNGKey(s) for s in seeds])


FLAGS = jnp.array([True, False, True])  # early stop per run: both cost functions in one batch


def run(init, chunk, k, num_chunks):
    state = init(k, FLAGS)
    for i in range(num_chunks):
        state = chunk(state, i)
    return state


def test_chunks_compile_once_and_fill_the_curve(ddpg):
    training, init, chunk, traces = ddpg
    state = run(init, chunk, keys(0, 1, 2), training.num_chunks)
    assert traces["chunk"] == 1
    p = state.progress
    assert np.all(np.asarray(p.evaluations) == 2)
    assert np.all(np.asarray(p.env_steps) >= 240)
    assert np.all(np.isfinite(np.asarray(p.eval_returns)))
    assert np.all(np.asarray(p.best_return) == np.max(np.asarray(p.eval_returns), axis=1))
    # every finished episode stored one (v_d, a, R) tuple
    assert np.all(np.asarray(state.buffer.size) == np.minimum(np.asarray(p.episodes), 300 // 30))


def test_same_key_same_run_other_key_other_run(ddpg):
    training, init, chunk, _ = ddpg
    a = run(init, chunk, keys(0, 1, 2), 1)
    b = run(init, chunk, keys(0, 1, 2), 1)
    c = run(init, chunk, keys(5, 6, 7), 1)
    leaves = lambda s: jax.tree.leaves(s.agent.actor_params)  # noqa: E731
    for x, y in zip(leaves(a), leaves(b), strict=True):
        np.testing.assert_array_equal(x, y)
    assert not np.allclose(leaves(a)[0], leaves(c)[0])
    assert not np.allclose(leaves(a)[0][0], leaves(a)[0][1])  # seeds differ within a batch


def test_vmapped_runs_match_runs_done_one_by_one(ddpg):
    """Also for the traced cost function: run 1 of the batch has early stop off."""
    training, init, chunk, _ = ddpg
    batched = run(init, chunk, keys(0, 1, 2), 2)
    np.testing.assert_array_equal(batched.early_stop, FLAGS)
    assert np.all(np.isfinite(np.asarray(batched.progress.eval_returns[:, 0])))
    single_chunk = jax.jit(training.run_chunk)
    single_init = jax.jit(training.init)
    for i, seed in enumerate((0, 1, 2)):
        single = single_init(jax.random.PRNGKey(seed), FLAGS[i])
        single = single_chunk(single_chunk(single, 0), 1)
        np.testing.assert_allclose(
            batched.progress.eval_returns[i], single.progress.eval_returns, rtol=1e-4, atol=1e-3
        )
        for x, y in zip(
            jax.tree.leaves(batched.agent.actor_params),
            jax.tree.leaves(single.agent.actor_params),
            strict=True,
        ):
            np.testing.assert_allclose(x[i], y, rtol=1e-4, atol=1e-5)


def tiny_td3_config(**overrides) -> TrainConfig:
    """One update per iteration of 2 envs, so the actor steps on every other iteration."""
    base = dict(
        policy="structured",
        total_steps=80,
        eval_every=40,
        num_envs=2,
        updates_per_step=0.5,
        eval_episodes=2,
        random_steps=40,
        buffer_size=100,
        td3=TD3Config(actor_hidden=(16,), critic_hidden=(16,), batch_size=8),
        task=TINY_TASK,
        progress=False,
    )
    return TrainConfig(**(base | overrides))


@pytest.fixture(scope="module")
def td3_training():
    """A tiny TD3 run of the structured policy, its chunk compiled once."""
    training = make_train(tiny_td3_config())
    return jax.jit(training.init), jax.jit(training.run_chunk)


def test_vmapped_runs_skip_the_random_phase_and_the_actor_step_for_real():
    """The chunk index and the actor-step flags stay unbatched under vmap, so the program keeps
    two real conditionals: the updates (skipped in the random phase) and, inside, the actor
    step. A batched predicate, such as each
    run's own step counter or a chunk index per run, turns each into a select that computes it."""
    cfg = tiny_td3_config(seeds=2)
    training = make_train(cfg)
    states = jax.eval_shape(jax.vmap(training.init), seed_keys(cfg))
    shared = jax.make_jaxpr(training.vmapped_chunk)(states, 0)
    assert str(shared).count(" cond[") == 2
    per_run = jax.make_jaxpr(jax.vmap(training.run_chunk))(states, jnp.zeros(2, jnp.int32))
    assert str(per_run).count(" cond[") == 0
    # `train` scans over the chunk index, which stays unbatched in `jax.vmap(train)` too
    whole = jax.make_jaxpr(jax.vmap(training.train))(seed_keys(cfg))
    assert str(whole).count(" cond[") == 2


def test_td3_run_stores_every_transition_and_learns_after_the_random_phase(td3_training):
    init, chunk = td3_training
    state = chunk(init(jax.random.PRNGKey(0)), 0)
    assert int(state.progress.env_steps) == 40 and int(state.buffer.size) == 40
    assert int(state.agent.steps) == 1  # the updates start at the last step of the random phase
    state = chunk(state, 1)
    assert int(state.buffer.size) == 80 and int(state.agent.steps) == 1 + 20
    assert int(state.progress.evaluations) == 2
    # every update stepped the critic, every second one the actor (the shared flags)
    assert int(state.agent.critic_opt_state[0].count) == 21
    assert int(state.agent.actor_opt_state[0].count) == 21 // 2
    # rewards in the buffer are the env's, actions within [-1, 1]
    sample, weight = lean_buffer.sample(state.buffer, jax.random.PRNGKey(1), 64)
    assert np.all(np.abs(np.asarray(sample.action)) <= 1.0)
    assert np.all(np.asarray(sample.reward) <= 1.0)
    assert np.all(np.asarray(weight) == 1.0)
    # each obs was rebuilt from the previous slot or the reset template: same v_d, finite
    np.testing.assert_array_equal(sample.obs[:, 0], sample.next_obs[:, 0])
    assert np.all(np.isfinite(np.asarray(sample.obs)))


def test_a_nan_env_is_quarantined_while_the_others_train(td3_training):
    init, chunk = td3_training
    state = init(jax.random.PRNGKey(0))
    data = state.env_state.data
    poisoned = data.replace(qvel=data.qvel.at[0].set(jnp.nan))
    state = chunk(state.replace(env_state=state.env_state.replace(data=poisoned)), 0)
    assert int(state.progress.nonfinite_events) == 1
    # every step of the healthy env is valid, the bad step is stored with weight 0
    assert int(state.buffer.size) == 40 and int(np.sum(state.buffer.valid)) == 40 - 1
    assert all(np.all(np.isfinite(np.asarray(x))) for x in jax.tree.leaves(state.buffer))
    assert all(np.all(np.isfinite(np.asarray(x))) for x in jax.tree.leaves(state.agent))
    assert np.all(np.isfinite(np.asarray(state.env_state.obs)))
    state = chunk(state, 1)  # the reset env trains on
    assert int(np.sum(state.buffer.valid)) == 80 - 1 and int(state.progress.nonfinite_events) == 1
