"""Plain NumPy re-implementations of docs/MODEL.md §2-3, written independently of mjx_quad."""

import numpy as np

L = 0.283


def foot(q1, q2):
    x = L * np.sin(q1) + L * np.sin(q1 + q2)
    z = -L * np.cos(q1) - L * np.cos(q1 + q2)
    return x, z


def polar_jacobian(q1, q2):
    # closed form for equal links: r = 2 l cos(q2/2), theta = q1 + q2/2
    return np.array([[0.0, -L * np.sin(q2 / 2)], [1.0, 0.5]])


def impedance_torque(q, qd, p_des, v_des, gains, limit=100.0):
    """Torques (2,) for one leg; p_des, v_des Cartesian; gains (k_r, k_th, b_r, b_th)."""
    k_r, k_th, b_r, b_th = gains
    q1, q2 = q
    r, th = 2 * L * np.cos(q2 / 2), q1 + q2 / 2
    jac = polar_jacobian(q1, q2)
    r_dot, th_dot = jac @ qd
    x, z = p_des
    r_des, th_des = np.hypot(x, z), np.arctan2(x, -z)
    r_dot_des = (x * v_des[0] + z * v_des[1]) / r_des
    th_dot_des = (-z * v_des[0] + x * v_des[1]) / r_des**2
    force = np.array(
        [
            k_r * (r_des - r) + b_r * (r_dot_des - r_dot),
            k_th * (th_des - th) + b_th * (th_dot_des - th_dot),
        ]
    )
    return np.clip(jac.T @ force, -limit, limit)
