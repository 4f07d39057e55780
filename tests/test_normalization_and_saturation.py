"""Observation statistics, the actor-saturation metric, and matmul precision by computation."""

import dataclasses
import types

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from flax import struct

from mjx_quad.learn.agents import normalization, td3
from mjx_quad.learn.agents.networks import (
    LinearSigmoidActor,
    TanhActor,
    linear_sigmoid_actor_from_params,
)
from mjx_quad.learn.agents.types import Transition
from mjx_quad.sim.env import EnvConfig, QuadrupedEnv, TaskConfig
from mjx_quad.sim.rollout import (
    mean_output,
    reset_batch,
    run_episodes,
    saturation,
    saturation_per_output,
)
from mjx_quad.sim.saturation import centred_output, saturated_fraction, saturated_outputs

OBS_SIZE = 3


def test_running_statistics_match_numpy_over_weighted_batches():
    rng = np.random.default_rng(0)
    batches = [rng.normal(3.0, 2.0, (n, OBS_SIZE)).astype(np.float32) for n in (5, 1, 12)]
    weights = [np.array([1, 1, 0, 1, 1.0]), np.ones(1), (rng.random(12) > 0.3).astype(float)]
    stats = normalization.init(OBS_SIZE)
    for batch, weight in zip(batches, weights, strict=True):
        stats = normalization.update(stats, jnp.asarray(batch), jnp.asarray(weight, jnp.float32))
    kept = np.concatenate([b[w > 0] for b, w in zip(batches, weights, strict=True)])
    mean, std = normalization.mean_and_std(stats)
    assert float(stats.count) == len(kept)
    np.testing.assert_allclose(mean, kept.mean(axis=0), rtol=1e-5)
    np.testing.assert_allclose(std, kept.std(axis=0), rtol=1e-4)
    x = jnp.asarray(kept[:2])
    np.testing.assert_allclose(
        normalization.normalize(x, stats), (kept[:2] - kept.mean(0)) / kept.std(0), rtol=1e-4
    )


def test_unused_statistics_are_exactly_the_identity():
    stats = normalization.init(OBS_SIZE)
    nothing = normalization.update(stats, jnp.full((4, OBS_SIZE), 7.0), jnp.zeros(4))
    x = jnp.array([[1e-7, -250.0, 3.3]])
    for s in (stats, nothing):
        np.testing.assert_array_equal(normalization.normalize(x, s), x)
    constant = normalization.update(stats, jnp.ones((3, OBS_SIZE)), jnp.ones(3))
    _, std = normalization.mean_and_std(constant)
    np.testing.assert_allclose(std, normalization.STD_FLOOR)


def test_a_normalizing_update_is_the_update_on_normalized_transitions():
    """TD3 with statistics equals TD3 without them fed the normalized observations, and the
    acting params carry them to `policy`."""
    config = td3.TD3Config(actor_hidden=(16,), critic_hidden=(16,), batch_size=8)
    rng = np.random.default_rng(1)
    raw = rng.normal(5.0, 30.0, (8, OBS_SIZE)).astype(np.float32)
    nxt = rng.normal(5.0, 30.0, (8, OBS_SIZE)).astype(np.float32)
    batch = Transition(
        obs=jnp.asarray(raw),
        action=jnp.asarray(rng.uniform(-1, 1, (8, 2)), jnp.float32),
        reward=jnp.asarray(rng.normal(size=8), jnp.float32),
        next_obs=jnp.asarray(nxt),
        terminated=jnp.zeros(8),
    )
    fresh = td3.init(jax.random.key(0), OBS_SIZE, 2, config)
    observed = td3.observe(fresh, jnp.concatenate([batch.obs, batch.next_obs]), jnp.ones(16))
    stats = observed.observation_statistics
    normalized = batch.replace(
        obs=normalization.normalize(batch.obs, stats),
        next_obs=normalization.normalize(batch.next_obs, stats),
    )
    key = jax.random.key(1)
    a, _ = td3.update(observed, batch, key, config, actor_step=True)
    b, _ = td3.update(fresh, normalized, key, config, actor_step=True)
    for x, y in zip(
        jax.tree.leaves(a.critic_params), jax.tree.leaves(b.critic_params), strict=True
    ):
        np.testing.assert_allclose(x, y, rtol=1e-5, atol=1e-6)
    np.testing.assert_allclose(
        td3.policy(td3.acting_params(a), batch.obs),
        td3.policy(a.actor_params, normalized.obs),
        rtol=1e-5,
        atol=1e-6,
    )


def _constant_tanh_actor(pre_activation: np.ndarray, obs_size: int) -> dict:
    """A TanhActor whose pre-tanh output is `pre_activation` for every observation."""
    actor = TanhActor(len(pre_activation), (4,))
    params = actor.init(jax.random.key(0), jnp.zeros(obs_size))
    params = jax.tree.map(jnp.zeros_like, params)
    last = params["params"]["mlp"]["layer_1"]
    last["bias"] = jnp.asarray(pre_activation, jnp.float32)
    return params


def test_saturation_of_hand_made_actors_with_known_pre_activations():
    u = np.array([0.0, 1.0, 3.5, -4.0, 10.0, -2.9, 0.5, 30.0])  # 4 of 8 beyond |3|
    params = _constant_tanh_actor(u, 26)
    action = td3.policy(params, jnp.ones((5, 26)))
    np.testing.assert_allclose(saturated_fraction(action, -1.0), 0.5)
    sigmoid = LinearSigmoidActor(4)
    sig_params = jax.tree.map(jnp.zeros_like, sigmoid.init(jax.random.key(0), jnp.zeros(1)))
    sig_params["params"]["linear"]["bias"] = jnp.array([2.9, -3.2, 6.0, 0.0])  # 2 of 4
    module = linear_sigmoid_actor_from_params(sig_params)
    np.testing.assert_allclose(
        saturated_fraction(module.apply(sig_params, jnp.ones((3, 1))), 0.0), 0.5
    )
    with pytest.raises(ValueError, match="start at -1"):
        saturated_fraction(action, 0.5)


def test_per_output_saturation_and_centred_output_of_hand_made_actors():
    """Each output's saturation and its centred output tanh(u) (tanh(u / 2) for a sigmoid)."""
    u = np.array([0.0, 1.0, 3.5, -4.0, 10.0, -2.9, 0.5, 30.0])
    action = td3.policy(_constant_tanh_actor(u, 26), jnp.ones((5, 26)))
    expected = np.broadcast_to(np.abs(u) > 3, (5, 8))
    np.testing.assert_array_equal(saturated_outputs(action, -1.0), expected)
    np.testing.assert_allclose(
        centred_output(action, -1.0), np.tanh(np.broadcast_to(u, (5, 8))), rtol=1e-6
    )
    sigmoid = LinearSigmoidActor(4)
    sig_params = jax.tree.map(jnp.zeros_like, sigmoid.init(jax.random.key(0), jnp.zeros(1)))
    u = np.array([2.9, -3.2, 6.0, 0.0])
    sig_params["params"]["linear"]["bias"] = jnp.asarray(u, jnp.float32)
    sig_action = sigmoid.apply(sig_params, jnp.ones((3, 1)))
    np.testing.assert_array_equal(saturated_outputs(sig_action, 0.0)[0], [False, True, True, False])
    np.testing.assert_allclose(centred_output(sig_action, 0.0)[0], np.tanh(u / 2), atol=1e-6)
    with pytest.raises(ValueError, match="start at -1"):
        centred_output(action, 0.5)


@struct.dataclass
class _CountdownState:
    """A stand-in env state: obs[0] counts the steps, an episode ends when `steps_left` is 0."""

    obs: jnp.ndarray
    steps_left: jnp.ndarray
    reward: jnp.ndarray
    nonfinite: jnp.ndarray
    metrics: dict

    @property
    def done(self) -> jnp.ndarray:
        return self.steps_left <= 0


def _countdown_step(state: _CountdownState, action: jnp.ndarray) -> _CountdownState:
    return state.replace(
        obs=state.obs + 1.0, steps_left=state.steps_left - 1, reward=jnp.ones_like(state.reward)
    )


def test_per_output_records_are_over_the_live_steps_of_the_batch():
    """Episodes of 3 and 1 steps, the actor's pre-activations changing with the step: the shares
    and means count the 4 live steps only, not the shorter episode's steps after its end."""
    env = types.SimpleNamespace(
        step=_countdown_step,
        actor_input=lambda obs: obs,
        policy=types.SimpleNamespace(action_low=-1.0, action_size=2),
    )
    u = np.array([[5.0, -5.0], [0.0, -5.0], [5.0, 0.5]], np.float32)  # by step
    starts = _CountdownState(
        obs=jnp.zeros((2, 1)),
        steps_left=jnp.array([3, 1]),
        reward=jnp.zeros(2),
        nonfinite=jnp.zeros(2, bool),
        metrics={"fallen": jnp.zeros(2)},
    )

    def actor(obs):
        return jnp.tanh(jnp.asarray(u)[obs[:, 0].astype(jnp.int32)])

    _, result = run_episodes(env, starts, actor, num_steps=10)
    live = np.array([[1, 1, 1], [1, 0, 0]], bool)  # (env, step)
    live_u = np.concatenate([u[live[b]] for b in range(2)])
    np.testing.assert_array_equal(result.length, [3, 1])
    np.testing.assert_allclose(saturation_per_output(result), np.mean(np.abs(live_u) > 3, axis=0))
    np.testing.assert_allclose(mean_output(result), np.mean(np.tanh(live_u), axis=0), rtol=1e-6)
    np.testing.assert_allclose(saturation(result), np.mean(saturation_per_output(result)))
    _, empty = run_episodes(env, starts, actor, num_steps=10, active=False)
    np.testing.assert_array_equal(saturation_per_output(empty), [0.0, 0.0])
    np.testing.assert_array_equal(mean_output(empty), [0.0, 0.0])


@pytest.mark.slow
def test_an_episodes_saturation_is_the_share_over_its_live_steps():
    """The direct policy's actor with 3 of 8 outputs saturated, through `run_episodes`."""
    env = QuadrupedEnv(EnvConfig(policy="direct", task=TaskConfig(episode_steps=7)))
    params = _constant_tanh_actor(np.array([0.0, 0.1, 5.0, -0.2, -6.0, 0.3, 4.0, 0.0]), 26)
    starts = reset_batch(env, jax.random.key(0), 2)
    _, result = jax.jit(lambda s: run_episodes(env, s, lambda x: td3.policy(params, x)))(starts)
    np.testing.assert_allclose(result.saturated, 3 / 8 * np.asarray(result.length), rtol=1e-6)
    assert float(saturation(result)) == pytest.approx(3 / 8)
    np.testing.assert_array_equal(saturation_per_output(result), [0, 0, 1, 0, 1, 0, 1, 0])


def _dot_precisions(jaxpr) -> list:
    """The precision of every dot_general in a (closed) jaxpr, sub-jaxprs included."""
    found = []
    for eqn in jaxpr.eqns:
        if eqn.primitive.name == "dot_general":
            found.append(eqn.params["precision"])
        for sub in jax.core.jaxprs_in_params(eqn.params):
            found += _dot_precisions(sub)
    return found


@pytest.mark.slow
def test_the_env_step_keeps_its_physics_at_the_highest_precision():
    env = QuadrupedEnv(EnvConfig(policy="structured"))
    state = jax.eval_shape(env.reset, jax.random.key(0))
    with jax.default_matmul_precision("bfloat16"):
        jaxpr = jax.make_jaxpr(env._step)(state, jnp.zeros(20))
    precisions = _dot_precisions(jaxpr.jaxpr)
    assert precisions and all(
        p == (jax.lax.Precision.HIGHEST, jax.lax.Precision.HIGHEST) for p in precisions
    )


@pytest.mark.parametrize("precision", ["tensorfloat32", "bfloat16"])
def test_the_networks_take_the_configured_precision(precision):
    from mjx_quad.learn.acting import policy_function
    from mjx_quad.learn.config import NETWORK_PRECISIONS, TrainConfig

    cfg = TrainConfig(policy="direct", matmul_precision=precision)
    params = _constant_tanh_actor(np.zeros(8), 26)
    jaxpr = jax.make_jaxpr(policy_function(cfg))(params, jnp.zeros(26))
    expected = (
        jax.lax.DotAlgorithmPreset.BF16_BF16_F32
        if precision == "bfloat16"
        else (jax.lax.Precision.HIGH, jax.lax.Precision.HIGH)
    )
    assert NETWORK_PRECISIONS[precision]
    assert _dot_precisions(jaxpr.jaxpr) == [expected, expected]
    default = dataclasses.replace(cfg, matmul_precision=TrainConfig.matmul_precision)
    highest = (jax.lax.Precision.HIGHEST, jax.lax.Precision.HIGHEST)
    assert set(
        _dot_precisions(jax.make_jaxpr(policy_function(default))(params, jnp.zeros(26)).jaxpr)
    ) == {highest}
