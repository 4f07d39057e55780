"""Task-space impedance law in polar coordinates (docs/MODEL.md §3, the paper's Eq. 3).

    F_r  = k_r (r_des - r) + b_r (r_dot_des - r_dot)
    F_th = k_th (th_des - th) + b_th (th_dot_des - th_dot)
    tau = J_polar(q)^T F, clipped to the motor limit.

No gravity or feed-forward term, as in the paper.
"""

import jax.numpy as jnp
from flax import struct

from mjx_quad.sim.controllers import kinematics

# Gain = scale * (3 a + 0.01) for a normalized action a in [0, 1]; order (k_r, k_th, b_r, b_th).
GAIN_SCALES = (5000.0, 100.0, 200.0, 8.0)
TORQUE_LIMIT = 100.0


@struct.dataclass
class ImpedanceGains:
    """Polar impedance gains in SI units: N/m, N*m/rad, N*s/m, N*m*s/rad."""

    k_r: jnp.ndarray
    k_theta: jnp.ndarray
    b_r: jnp.ndarray
    b_theta: jnp.ndarray


@struct.dataclass
class PolarTarget:
    """Desired foot state per leg in polar coordinates, each of shape (..., legs)."""

    r: jnp.ndarray
    theta: jnp.ndarray
    r_dot: jnp.ndarray
    theta_dot: jnp.ndarray


def decode_gains(a: jnp.ndarray) -> ImpedanceGains:
    """Four normalized actions in [0, 1] (k_r, k_th, b_r, b_th order) to SI gains."""
    g = [s * (3.0 * a[..., i] + 0.01) for i, s in enumerate(GAIN_SCALES)]
    return ImpedanceGains(k_r=g[0], k_theta=g[1], b_r=g[2], b_theta=g[3])


def target_from_cartesian(p: jnp.ndarray, v: jnp.ndarray) -> PolarTarget:
    """Polar target from desired foot positions p[..., legs, 2] and velocities v[..., legs, 2]."""
    polar, polar_dot = kinematics.cartesian_to_polar_state(p, v)
    return PolarTarget(polar[..., 0], polar[..., 1], polar_dot[..., 0], polar_dot[..., 1])


def torque(
    q: jnp.ndarray,
    qd: jnp.ndarray,
    target: PolarTarget,
    gains: ImpedanceGains,
    torque_limit: float = TORQUE_LIMIT,
) -> jnp.ndarray:
    """Joint torques (..., legs, 2) for leg angles q and rates qd of shape (..., legs, 2).

    Each gain broadcasts against the target arrays: a scalar is one set shared by all legs.
    """
    jac = kinematics.polar_jacobian(q)
    polar = kinematics.to_polar(kinematics.foot_position(q))
    polar_dot = (jac @ qd[..., None])[..., 0]
    f_r = gains.k_r * (target.r - polar[..., 0]) + gains.b_r * (target.r_dot - polar_dot[..., 0])
    f_theta = gains.k_theta * (target.theta - polar[..., 1]) + gains.b_theta * (
        target.theta_dot - polar_dot[..., 1]
    )
    force = jnp.stack([f_r, f_theta], axis=-1)
    tau = (jnp.swapaxes(jac, -1, -2) @ force[..., None])[..., 0]
    return jnp.clip(tau, -torque_limit, torque_limit)
