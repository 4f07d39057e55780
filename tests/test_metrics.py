"""Gait metrics against hand-computed values on synthetic trajectories."""

import numpy as np
import pytest

from mjx_quad.sim import gait_metrics


def test_cost_of_transport_by_hand():
    torque = np.array([[10.0, -5.0], [2.0, 4.0]])
    qd = np.array([[1.0, 2.0], [-3.0, 0.5]])
    power = gait_metrics.joint_power(torque, qd)
    np.testing.assert_allclose(power, [10 + 10, 6 + 2])
    np.testing.assert_allclose(gait_metrics.joint_power(torque, qd, positive_only=True), [10, 2])
    # mean power 14 W, 14 kg, 2 m/s: COT = 14 / (14 * 9.81 * 2)
    cot = gait_metrics.cost_of_transport(power, 14.0, np.array([1.0, 3.0]))
    assert cot == pytest.approx(14 / (14 * 9.81 * 2))
    assert gait_metrics.cost_of_transport(power, 14.0, np.array([0.0, -1.0])) == float("inf")


def test_stability_is_the_standard_deviation():
    pitch = np.array([0.1, -0.1, 0.1, -0.1])
    height = np.array([0.4, 0.4, 0.5, 0.5])
    got = gait_metrics.stability(pitch, height)
    assert got["std_pitch"] == pytest.approx(0.1) and got["std_height"] == pytest.approx(0.05)


def test_periodicity_separates_a_periodic_from_a_random_trajectory():
    t = np.arange(2000) * 0.01
    hip = 0.4 * np.sin(2 * np.pi * 2.5 * t) - 0.6
    knee = 1.4 + 0.3 * np.cos(2 * np.pi * 2.5 * t)
    periodic = gait_metrics.periodicity_score(hip, knee)
    rng = np.random.default_rng(0)
    noisy = gait_metrics.periodicity_score(
        rng.normal(-0.6, 0.4, t.size), rng.normal(1.4, 0.3, t.size)
    )
    assert periodic < 0.01 and noisy > 0.3
    assert (
        len(gait_metrics.stride_return_points(hip, knee)) == 49
    )  # 50 strides in 20 s, 49 crossings
    assert np.isnan(gait_metrics.periodicity_score(np.zeros(10), np.zeros(10)))
