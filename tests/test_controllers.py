"""Leg kinematics, impedance law and trot planner against references and finite differences."""

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
import numpy_reference as ref
import pytest

from mjx_quad.sim import robot
from mjx_quad.sim.controllers import impedance, kinematics, planner

RNG = np.random.default_rng(0)


def random_leg_angles(n):
    hip = RNG.uniform(np.deg2rad(-80), np.deg2rad(80), n)
    knee = RNG.uniform(np.deg2rad(10), np.deg2rad(170), n)
    return np.stack([hip, knee], axis=-1)


def test_forward_kinematics_matches_mujoco_foot_sites():
    model = robot.load_model(robot.PhysicsConfig())
    data = mujoco.MjData(model)
    for _ in range(20):
        data.qpos[:] = 0.0
        data.qpos[robot.ROOT_Z] = 1.0
        q = random_leg_angles(4)
        data.qpos[robot.LEG_JOINTS] = q.reshape(-1)
        mujoco.mj_kinematics(model, data)
        for leg in range(4):
            hip_x = 0.3 if leg < 2 else -0.3
            expected = data.site_xpos[leg][[0, 2]] - np.array([hip_x, 1.0])
            got = np.asarray(kinematics.foot_position(jnp.asarray(q[leg])))
            np.testing.assert_allclose(got, expected, atol=1e-5)


def test_positive_angles_move_the_foot_forward():
    x0 = kinematics.foot_position(jnp.array([0.0, 0.5]))[0]
    x1 = kinematics.foot_position(jnp.array([0.1, 0.5]))[0]
    x2 = kinematics.foot_position(jnp.array([0.0, 0.6]))[0]
    assert x1 > x0 and x2 > x0


@pytest.mark.parametrize("which", ["cartesian", "polar"])
def test_jacobians_match_finite_differences(which):
    fn = {
        "cartesian": kinematics.foot_position,
        "polar": lambda q: kinematics.to_polar(kinematics.foot_position(q)),
    }[which]
    jac_fn = {"cartesian": kinematics.foot_jacobian, "polar": kinematics.polar_jacobian}[which]
    q = random_leg_angles(50)
    eps = 1e-4
    q64 = q.astype(np.float64)
    for i in range(50):
        numeric = np.zeros((2, 2))
        for j in range(2):
            dq = np.zeros(2)
            dq[j] = eps
            plus = np.asarray(fn(jnp.asarray(q64[i] + dq)), np.float64)
            minus = np.asarray(fn(jnp.asarray(q64[i] - dq)), np.float64)
            numeric[:, j] = (plus - minus) / (2 * eps)
        np.testing.assert_allclose(np.asarray(jac_fn(jnp.asarray(q[i]))), numeric, atol=2e-3)


def test_polar_jacobian_closed_form_for_equal_links():
    q = random_leg_angles(100)
    got = np.asarray(kinematics.polar_jacobian(jnp.asarray(q)))
    for i in range(100):
        np.testing.assert_allclose(got[i], ref.polar_jacobian(*q[i]), atol=1e-5)
    polar = np.asarray(kinematics.to_polar(kinematics.foot_position(jnp.asarray(q))))
    np.testing.assert_allclose(polar[:, 0], 2 * ref.L * np.cos(q[:, 1] / 2), atol=1e-5)
    np.testing.assert_allclose(polar[:, 1], q[:, 0] + q[:, 1] / 2, atol=1e-5)


def test_impedance_law_matches_numpy_reference():
    n = 200
    q = random_leg_angles(n)
    qd = RNG.normal(0, 3, (n, 2))
    p_des = np.stack([RNG.uniform(-0.3, 0.3, n), RNG.uniform(-0.55, -0.25, n)], axis=-1)
    v_des = RNG.normal(0, 2, (n, 2))
    a = RNG.uniform(0, 1, (n, 4))
    gains = impedance.decode_gains(jnp.asarray(a))
    target = impedance.target_from_cartesian(jnp.asarray(p_des), jnp.asarray(v_des))
    got = np.asarray(impedance.torque(jnp.asarray(q), jnp.asarray(qd), target, gains))
    saturated = 0
    for i in range(n):
        g = [s * (3 * a[i, k] + 0.01) for k, s in enumerate((5000, 100, 200, 8))]
        expected = ref.impedance_torque(q[i], qd[i], p_des[i], v_des[i], g)
        np.testing.assert_allclose(got[i], expected, rtol=1e-3, atol=1e-2)
        saturated += np.any(np.abs(expected) >= 100)
    assert 0 < saturated < n  # both the linear and the clipped regime were exercised


def test_gain_ranges():
    low, high = impedance.decode_gains(jnp.zeros(4)), impedance.decode_gains(jnp.ones(4))
    np.testing.assert_allclose([low.k_r, low.k_theta, low.b_r, low.b_theta], [50, 1, 2, 0.08])
    np.testing.assert_allclose(
        [high.k_r, high.k_theta, high.b_r, high.b_theta], [15050, 301, 602, 24.08], rtol=1e-6
    )


def test_bezier_passes_through_end_points_and_derivative_matches_finite_differences():
    points = planner.scale_control_points(jnp.asarray(RNG.uniform(0.6, 1.1, 10), jnp.float32))
    start, _ = planner.bezier(points, jnp.array(0.0))
    end, _ = planner.bezier(points, jnp.array(1.0))
    np.testing.assert_allclose(start, points[0], atol=1e-6)
    np.testing.assert_allclose(end, points[-1], atol=1e-6)
    s = jnp.linspace(0.02, 0.98, 25)
    eps = 1e-3
    plus, _ = planner.bezier(points, s + eps)
    minus, _ = planner.bezier(points, s - eps)
    _, derivative = planner.bezier(points, s)
    np.testing.assert_allclose(derivative, (plus - minus) / (2 * eps), atol=2e-3)


def test_stance_goes_from_last_to_first_control_point_at_the_commanded_speed():
    action = jnp.asarray(RNG.uniform(0, 1, 16), jnp.float32)
    v_d = jnp.float32(2.5)
    params = planner.decode(action, v_d)
    p0, v0 = planner.stance(params.control_points, params.delta, params.t_stance, jnp.array(0.0))
    p1, _ = planner.stance(params.control_points, params.delta, params.t_stance, jnp.array(1.0))
    np.testing.assert_allclose(p0, params.control_points[-1], atol=1e-6)
    np.testing.assert_allclose(p1, params.control_points[0], atol=1e-6)
    np.testing.assert_allclose(v0[0], -v_d / params.k_t, rtol=1e-5)


@pytest.mark.parametrize("t_stance, t_swing", [(0.13, 0.275), (0.4, 0.1), (0.08, 0.08), (1.0, 0.3)])
def test_gait_clock_is_periodic_for_any_stance_and_swing_time(t_stance, t_swing):
    dt = 0.01
    period = t_stance + t_swing
    phase = jnp.array(0.0)
    phases = []
    n = int(round(10 * period / dt))
    for _ in range(n):
        phases.append(float(phase))
        phase = planner.advance_phase(phase, jnp.array(period), dt, jnp.array(False))
    phases = np.array(phases)
    lag = int(round(period / dt))
    if abs(lag * dt - period) < 1e-9:  # an exact multiple: the sequence repeats exactly
        circular = np.abs((phases[lag:] - phases[:-lag] + 0.5) % 1.0 - 0.5)
        assert circular.max() < 1e-4
    # each leg spends the fraction T_st / T of the time in stance, FL/BR and FR/BL in antiphase
    leg = np.asarray(jax.vmap(planner.leg_phases)(jnp.asarray(phases)))
    stance = leg < t_stance / period
    np.testing.assert_allclose(stance.mean(axis=0), t_stance / period, atol=0.06)
    assert np.array_equal(stance[:, 0], stance[:, 3]) and np.array_equal(stance[:, 1], stance[:, 2])


def test_front_left_touchdown_resynchronizes_the_clock_only_late_in_the_stride():
    period = jnp.array(0.4)
    early = planner.advance_phase(jnp.array(0.5), period, 0.01, jnp.array(True))
    late = planner.advance_phase(jnp.array(0.93), period, 0.01, jnp.array(True))
    assert float(early) == pytest.approx(0.525) and float(late) == 0.0
