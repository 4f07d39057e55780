"""Planar two-link leg kinematics in the hip frame (x forward, z up), docs/MODEL.md §2.

Angles follow the robot's convention: q_hip is the thigh's angle from the downward vertical,
positive forward; q_knee is the shank's angle relative to the thigh. Every function works on
arrays of any leading shape (legs, envs, ...); the last axis of `q` holds (hip, knee).
"""

import jax.numpy as jnp

THIGH_LENGTH = 0.283
SHANK_LENGTH = 0.283


def foot_position(q: jnp.ndarray, l1: float = THIGH_LENGTH, l2: float = SHANK_LENGTH):
    """Foot (x, z) in the hip frame for joint angles q[..., (hip, knee)]; returns shape (..., 2)."""
    q1, q12 = q[..., 0], q[..., 0] + q[..., 1]
    x = l1 * jnp.sin(q1) + l2 * jnp.sin(q12)
    z = -(l1 * jnp.cos(q1) + l2 * jnp.cos(q12))
    return jnp.stack([x, z], axis=-1)


def foot_jacobian(q: jnp.ndarray, l1: float = THIGH_LENGTH, l2: float = SHANK_LENGTH):
    """d(x, z)/dq, shape (..., 2, 2): rows (x, z), columns (hip, knee)."""
    q1, q12 = q[..., 0], q[..., 0] + q[..., 1]
    c1, c12 = jnp.cos(q1), jnp.cos(q12)
    s1, s12 = jnp.sin(q1), jnp.sin(q12)
    row_x = jnp.stack([l1 * c1 + l2 * c12, l2 * c12], axis=-1)
    row_z = jnp.stack([l1 * s1 + l2 * s12, l2 * s12], axis=-1)
    return jnp.stack([row_x, row_z], axis=-2)


def to_polar(p: jnp.ndarray):
    """Cartesian (x, z) to polar (r, theta) with theta measured from straight down toward +x."""
    x, z = p[..., 0], p[..., 1]
    return jnp.stack([jnp.sqrt(x**2 + z**2), jnp.arctan2(x, -z)], axis=-1)


def polar_factor(p: jnp.ndarray):
    """d(r, theta)/d(x, z) at the point p = (x, z), shape (..., 2, 2)."""
    x, z = p[..., 0], p[..., 1]
    r2 = x**2 + z**2
    r = jnp.sqrt(r2)
    row_r = jnp.stack([x / r, z / r], axis=-1)
    row_theta = jnp.stack([-z / r2, x / r2], axis=-1)
    return jnp.stack([row_r, row_theta], axis=-2)


def polar_jacobian(q: jnp.ndarray, l1: float = THIGH_LENGTH, l2: float = SHANK_LENGTH):
    """d(r, theta)/dq, shape (..., 2, 2): the polar factor at the foot times the foot Jacobian."""
    return polar_factor(foot_position(q, l1, l2)) @ foot_jacobian(q, l1, l2)


def cartesian_to_polar_state(p: jnp.ndarray, v: jnp.ndarray):
    """A Cartesian foot target (p, v) to polar (r, theta) and (r_dot, theta_dot) at that point."""
    return to_polar(p), (polar_factor(p) @ v[..., None])[..., 0]
