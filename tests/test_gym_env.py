"""The Gymnasium env on native MuJoCo against the MJX env, step by step, and Gymnasium's own
env checker."""

import dataclasses

import gymnasium
import jax
import jax.numpy as jnp
import mujoco
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import mjx_quad  # noqa: F401  (registers the id)
from mjx_quad.interop.gym_env import ENV_ID, PlanarQuadrupedEnv
from mjx_quad.sim import reward, robot
from mjx_quad.sim.controllers import planner
from mjx_quad.sim.env import EnvConfig, QuadrupedEnv, TaskConfig, VelocitySchedule

STEPS = 100
STANDING_JOINTS = robot.standing_qpos(robot.load_model(robot.PhysicsConfig()))[robot.LEG_JOINTS]


def actions(policy: str, n: int) -> np.ndarray:
    """The hand-set trot for the highly structured policy; small random actions otherwise."""
    if policy == "highly_structured":
        return np.tile(np.asarray(planner.reference_action(), np.float32), (n, 1))
    size = PlanarQuadrupedEnv(policy).action_space.shape[0]
    scale = 0.3 if policy == "structured" else 0.2
    noise = np.random.default_rng(0).standard_normal((n, size))
    return np.clip(scale * noise, -1, 1).astype(np.float32)


def hold_pose(obs: np.ndarray) -> np.ndarray:
    """Direct torques (/100 N m) of a joint PD law towards the standing pose."""
    q, qd = obs[3:11], obs[14:22]
    return np.clip((300.0 * (STANDING_JOINTS - q) - 5.0 * qd) / 100.0, -1, 1).astype(np.float32)


@pytest.mark.slow
@pytest.mark.parametrize("policy", ["direct", "structured", "highly_structured"])
def test_native_mujoco_tracks_the_mjx_env_for_100_steps(policy):
    """float64 MuJoCo against float32 MJX: observations and rewards agree to float32 rounding
    grown over 100 contact-rich steps (measured: angles within 2e-4 rad, speeds within 2e-2 to
    7e-2, rewards within 2e-4). The direct policy holds the standing pose by a joint PD law computed
    from the MJX env's observation, and the other two take fixed or random actions."""
    native = gymnasium.make(ENV_ID, policy=policy, early_stop=False)
    mjx_env = QuadrupedEnv(EnvConfig(policy=policy, early_stop=False))
    obs, info = native.reset(seed=0, options={"v_d": 3.0})
    state = mjx_env.reset(jax.random.PRNGKey(0), velocity=VelocitySchedule.constant(3.0))
    np.testing.assert_allclose(obs, state.obs, atol=1e-6)
    native_return = mjx_return = 0.0
    fixed = actions(policy, STEPS)
    for k in range(STEPS):
        a = hold_pose(np.asarray(state.obs)) if policy == "direct" else fixed[k]
        obs, reward, terminated, truncated, info = native.step(a)
        state = mjx_env.step(state, jnp.asarray(a))
        mjx_obs = np.asarray(state.obs)
        np.testing.assert_allclose(obs[:11], mjx_obs[:11], atol=1e-3)  # v_d, height, angles
        # speeds of up to ~10 rad/s: to 1 % of that scale (the XLA CPU flags round differently)
        np.testing.assert_allclose(obs[11:22], mjx_obs[11:22], atol=0.1, rtol=2e-2)
        np.testing.assert_array_equal(obs[22:], mjx_obs[22:])  # foot contacts
        assert reward == pytest.approx(float(state.reward), abs=1e-3)
        assert (terminated, truncated) == (bool(state.terminated), bool(state.truncated))
        native_return += reward
        mjx_return += float(state.reward)
    assert native_return == pytest.approx(mjx_return, rel=1e-4, abs=1e-3)


@pytest.mark.slow
def test_a_fall_ends_both_envs_at_the_same_step():
    native = gymnasium.make(ENV_ID, policy="direct")
    mjx_env = QuadrupedEnv(EnvConfig(policy="direct"))
    native.reset(seed=0, options={"v_d": 3.0})
    state = mjx_env.reset(jax.random.PRNGKey(0), velocity=VelocitySchedule.constant(3.0))
    ended = []
    for a in actions("direct", STEPS):
        _, _, terminated, _, info = native.step(a)
        state = mjx_env.step(state, jnp.asarray(a))
        ended.append((terminated, bool(state.terminated)))
        if terminated:
            break
    assert all(n == m for n, m in ended) and ended[-1] == (True, True)
    assert info["fallen"] and len(ended) < STEPS  # random torques tip it over early


def test_gymnasiums_env_checker_passes_and_the_spaces_are_the_policies():
    for policy, size, low in (
        ("direct", 8, -1),
        ("structured", 20, -1),
        ("highly_structured", 16, 0),
    ):
        env = gymnasium.make(ENV_ID, policy=policy)
        assert env.action_space.shape == (size,) and env.action_space.low.min() == low
        assert env.observation_space.shape == (26,)
        check_env(env.unwrapped, skip_render_check=True)


def test_a_drawn_desired_speed_follows_the_seed_and_lies_in_the_task_range():
    env = gymnasium.make(ENV_ID, policy="highly_structured")
    first = env.reset(seed=3)[1]["desired_velocity"]
    assert env.reset(seed=3)[1]["desired_velocity"] == first
    assert 1.0 <= first <= 5.0


def test_the_episode_is_truncated_at_its_time_limit():
    from mjx_quad.sim.env import TaskConfig

    env = gymnasium.make(ENV_ID, policy="highly_structured", task=TaskConfig(episode_steps=5))
    env.reset(seed=0, options={"v_d": 2.0})
    reference = np.asarray(planner.reference_action(), np.float32)
    ends = [env.step(reference)[3] for _ in range(5)]
    assert ends == [False] * 4 + [True]


def test_both_envs_reward_one_moving_state_alike_term_by_term():
    """From one state with the torso moving and the legs swinging, one step under the same
    torques: each named reward term (the energy weight on) agrees to float32 rounding."""
    task = dataclasses.replace(TaskConfig(), energy_weight=1e-4)
    native = PlanarQuadrupedEnv("direct", task=task)
    mjx_env = QuadrupedEnv(EnvConfig(policy="direct", task=task))
    native.reset(options={"v_d": 2.0})
    state = mjx_env.reset(jax.random.PRNGKey(0), velocity=VelocitySchedule.constant(2.0))
    qvel = np.zeros(11)
    qvel[robot.ROOT_X], qvel[robot.LEG_JOINTS] = 1.2, np.linspace(-2.0, 2.0, 8)
    native.data.qvel[:] = qvel
    mujoco.mj_forward(native.model, native.data)
    state = state.replace(data=state.data.replace(qvel=jnp.asarray(qvel, jnp.float32)))
    action = np.linspace(-0.5, 0.5, 8).astype(np.float32)
    _, native_reward, _, _, info = native.step(action)
    state = mjx_env.step(state, jnp.asarray(action))
    for name in reward.TERMS:
        assert info[f"reward_{name}"] == pytest.approx(
            float(state.metrics[f"reward_{name}"]), rel=1e-4, abs=1e-6
        )
    assert info["reward_energy"] < -1e-3  # the energy term is really in play
    assert native_reward == pytest.approx(float(state.reward), rel=1e-4)
