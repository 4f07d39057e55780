"""Gait metrics of a rollout (the paper's Table II rows and Fig. 5), in NumPy on host arrays.

- Cost of transport COT = P_mean / (m g v_mean) with P = sum_j |tau_j qd_j| (our reading of the
  paper's "average power"); the positive-work-only variant uses sum_j max(tau_j qd_j, 0).
- Standard deviations of pitch and torso height over the run.
- Periodicity score of joint orbits: the spread of successive stride return points (a Poincare
  section where the hip angle crosses its mean upward), relative to the orbit's size. 0 for a
  perfectly periodic gait, about 1 or more for an aperiodic one.
"""

import numpy as np

from mjx_quad.sim.robot import GRAVITY


def cost_of_transport(power: np.ndarray, mass: float, forward_velocity: np.ndarray) -> float:
    """Mean mechanical power over m g times the mean forward speed (dimensionless)."""
    speed = float(np.mean(forward_velocity))
    return float(np.mean(power)) / (mass * GRAVITY * speed) if speed > 0 else float("inf")


def joint_power(torque: np.ndarray, joint_velocity: np.ndarray, positive_only: bool = False):
    """Per-time-step power sum_j |tau_j qd_j| (or sum_j max(tau_j qd_j, 0)); inputs (T, joints)."""
    work_rate = torque * joint_velocity
    return np.sum(np.maximum(work_rate, 0.0) if positive_only else np.abs(work_rate), axis=-1)


def stability(pitch: np.ndarray, height: np.ndarray) -> dict:
    """Standard deviations of pitch (rad) and torso height (m) over a run."""
    return {"std_pitch": float(np.std(pitch)), "std_height": float(np.std(height))}


def stride_return_points(hip: np.ndarray, knee: np.ndarray, band: float = 0.1) -> np.ndarray:
    """(hip, knee) where hip crosses its mean upward, linearly interpolated; shape (n, 2).

    A crossing counts only after the hip went below mean - band * std (hysteresis), so noise
    around the mean does not make extra strides.
    """
    centered = hip - np.mean(hip)
    low = -band * np.std(centered)
    points, armed = [], False
    for i in range(len(centered) - 1):
        armed = armed or centered[i] < low
        if armed and centered[i] < 0 <= centered[i + 1]:
            frac = -centered[i] / (centered[i + 1] - centered[i])
            points.append(
                [hip[i] + frac * (hip[i + 1] - hip[i]), knee[i] + frac * (knee[i + 1] - knee[i])]
            )
            armed = False
    return np.array(points).reshape(-1, 2)


def periodicity_score(hip: np.ndarray, knee: np.ndarray) -> float:
    """RMS spread of the stride return points over the RMS radius of the (hip, knee) orbit.

    NaN when fewer than 3 strides are seen (nothing to compare).
    """
    points = stride_return_points(hip, knee)
    if len(points) < 3:
        return float("nan")
    spread = np.sqrt(np.mean(np.sum((points - points.mean(axis=0)) ** 2, axis=-1)))
    orbit = np.stack([hip, knee], axis=-1)
    radius = np.sqrt(np.mean(np.sum((orbit - orbit.mean(axis=0)) ** 2, axis=-1)))
    return float(spread / radius) if radius > 0 else float("nan")
