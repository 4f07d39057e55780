"""The implicit-damping physics step against MuJoCo's own steps with known answers."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from mujoco import mjx

from mjx_quad.sim import integrator, robot
from mjx_quad.sim.controllers import planner
from mjx_quad.sim.env import EnvConfig, QuadrupedEnv, TaskConfig, VelocitySchedule

pytestmark = pytest.mark.slow  # every test here compiles a whole training program or rollout

DAMPING = 20.0  # N·m·s/rad; with |q̇| < 5 the torque stays inside the ±100 N·m actuator limit


@pytest.fixture(scope="module")
def start():
    """A mid-air state with nonzero velocities, so damping and contacts both matter."""
    mj_model = robot.load_model(robot.PhysicsConfig(physics_dt=0.01, substeps=1))
    model = mjx.put_model(mj_model)
    qpos = jnp.asarray(robot.standing_qpos(mj_model), jnp.float32)
    qvel = jnp.asarray(np.random.default_rng(0).uniform(-4.0, 4.0, mj_model.nv), jnp.float32)
    data = mjx.make_data(model).replace(qpos=qpos, qvel=qvel)
    return mj_model, model, data


def test_a_law_without_velocity_feedback_is_mujocos_euler_step(start):
    _, model, data = start
    torque = jnp.linspace(-20.0, 20.0, robot.NUM_JOINTS)
    ours, tau = jax.jit(lambda d: integrator.step(model, d, lambda q, qd: torque))(data)
    theirs = jax.jit(mjx.step)(model, data.replace(ctrl=torque))
    np.testing.assert_allclose(tau, torque)
    np.testing.assert_allclose(ours.qvel, theirs.qvel, rtol=1e-4, atol=1e-4)
    np.testing.assert_allclose(ours.qpos, theirs.qpos, rtol=1e-5, atol=1e-6)
    assert float(ours.time) == pytest.approx(float(theirs.time))


def test_a_damping_law_matches_mujocos_implicit_joint_damping(start):
    mj_model, _, data = start
    root_damped = mj_model.__copy__()
    root_damped.dof_damping[:3] = 5.0  # the model's own damping, integrated implicitly by both
    all_damped = root_damped.__copy__()
    all_damped.dof_damping[robot.LEG_JOINTS] = DAMPING
    model = mjx.put_model(root_damped)
    ours, tau = jax.jit(lambda d: integrator.step(model, d, lambda q, qd: -DAMPING * qd))(data)
    theirs = jax.jit(mjx.step)(mjx.put_model(all_damped), data)
    # the applied torque is the damping at the new velocity
    np.testing.assert_allclose(tau, -DAMPING * ours.qvel[robot.LEG_JOINTS], rtol=1e-4, atol=1e-3)
    np.testing.assert_allclose(ours.qvel, theirs.qvel, rtol=1e-4, atol=1e-4)
    np.testing.assert_allclose(ours.qpos, theirs.qpos, rtol=1e-5, atol=1e-6)


def test_the_explicit_step_of_the_same_law_differs(start):
    """Guards the test above: explicit damping at this step is far from the implicit answer."""
    _, model, data = start
    tau = -DAMPING * data.qvel[robot.LEG_JOINTS]
    explicit = jax.jit(mjx.step)(model, data.replace(ctrl=tau))
    implicit, _ = jax.jit(lambda d: integrator.step(model, d, lambda q, qd: -DAMPING * qd))(data)
    assert float(jnp.max(jnp.abs(explicit.qvel - implicit.qvel))) > 0.1


def test_the_env_with_implicit_damping_tracks_the_explicit_env_at_a_small_step():
    """At 0.002 s both treatments are stable, so they agree to O(h) over a few control steps."""
    action = planner.reference_action()

    def final_qpos(implicit: bool) -> jax.Array:
        physics = robot.PhysicsConfig(physics_dt=0.002, substeps=5, implicit_damping=implicit)
        task = TaskConfig(impedance_every_substep=True)
        env = QuadrupedEnv(EnvConfig(policy="highly_structured", task=task, physics=physics))
        state = env.reset(jax.random.key(0), velocity=VelocitySchedule.constant(3.0))
        state = jax.lax.fori_loop(0, 10, lambda _, s: env.step(s, action), state)
        return state.data.qpos

    explicit, implicit = jax.jit(lambda: (final_qpos(False), final_qpos(True)))()
    gap = jnp.abs(explicit - implicit)
    assert float(jnp.max(gap[:3])) < 3e-3  # torso x, z (m) and pitch (rad)
    assert 0.0 < float(jnp.max(gap[robot.LEG_JOINTS])) < 0.05  # rad


def test_implicit_damping_with_a_torque_held_over_substeps_is_one_clear_error():
    held = TaskConfig(impedance_every_substep=False)
    physics = robot.PhysicsConfig(physics_dt=0.005, substeps=2, implicit_damping=True)
    with pytest.raises(ValueError, match="implicit damping needs the torque law at every"):
        QuadrupedEnv(EnvConfig(physics=physics, task=held))
    # one physics step per control step: the law is evaluated once either way
    QuadrupedEnv(EnvConfig(physics=robot.PhysicsConfig(implicit_damping=True), task=held))
