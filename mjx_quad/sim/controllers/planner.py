"""Trot planner of the highly structured policy (docs/MODEL.md §5), and the other gaits of `GAITS`.

A gait clock (one phase fraction for the whole robot) places each leg in stance or swing; swing
follows a degree-11 Bezier curve through 12 scaled control points, stance a sinusoid from the last
control point back to the first. All functions are pure and work per env (vmap for batches).

Phase convention: the clock's phase phi in [0, 1) is the front-left leg's fraction of its stride;
FL and BR share it, FR and BL run half a stride later. A leg is in stance while its phase is below
T_st / T. When T changes (a new v_d), the phase fraction is kept, so the stride stretches smoothly.
"""

import math

import jax.numpy as jnp
import numpy as np
from flax import struct

from mjx_quad.sim.controllers.impedance import ImpedanceGains, decode_gains


def _constant(values, dtype) -> np.ndarray:
    # NumPy, not jnp: a jnp constant runs a jitted op at import, before any cache is configured
    array = np.array(values, dtype)
    array.setflags(write=False)
    return array


# Each leg's phase offset from the clock, in the robot's order FL, FR, BL, BR (`TaskConfig.gait`
# picks one). Trot (the paper's): diagonal pairs FL/BR and FR/BL half a stride apart; pace: the
# left legs and the right legs; bound: the front legs and the hind legs; pronk: all four at once.
GAITS = {
    "trot": _constant([0.0, 0.5, 0.5, 0.0], np.float32),
    "pace": _constant([0.0, 0.5, 0.0, 0.5], np.float32),
    "bound": _constant([0.0, 0.0, 0.5, 0.5], np.float32),
    "pronk": _constant([0.0, 0.0, 0.0, 0.0], np.float32),
}
LEG_PHASE_OFFSETS = GAITS["trot"]
# `task.gait = "learned"`: the offsets are part of the action, three more values in [0, 1] after
# the 16 planner parameters (FR, BL and BR from FL, whose offset stays 0)
LEARNED_GAIT = "learned"
LEARNED_OFFSET_ACTIONS = 3
GAIT_NAMES = (*GAITS, LEARNED_GAIT)

# Nominal swing control points (x, z) in the hip frame, metres.
NOMINAL_CONTROL_POINTS = _constant(
    [
        [-0.2, -0.5],
        [-0.3, -0.5],
        [-0.35, -0.35],
        [-0.35, -0.35],
        [-0.35, -0.35],
        [0.0, -0.35],
        [0.0, -0.35],
        [0.0, -0.30],
        [0.35, -0.30],
        [0.35, -0.30],
        [0.3, -0.5],
        [0.2, -0.5],
    ],
    np.float32,
)

# Which ratio c_k scales each control point's x and z (docs/MODEL.md §5).
_X_RATIO = _constant([0, 1, 2, 2, 2, 3, 3, 3, 4, 4, 5, 6], np.int32)
_Z_RATIO = _constant([9, 9, 7, 7, 7, 7, 7, 8, 8, 8, 9, 9], np.int32)

DEGREE = 11
_BINOMIAL = _constant([math.comb(DEGREE, i) for i in range(DEGREE + 1)], np.float32)
_BINOMIAL_D = _constant([math.comb(DEGREE - 1, i) for i in range(DEGREE)], np.float32)

RESYNC_FRACTION = 0.9  # a FL touchdown restarts the stride once this fraction of T has elapsed
DELTA_SCALE = 0.04  # stance sinusoid amplitude delta = 0.04 a4 metres
SWING_TIME_SCALE = 0.25  # T_sw = 0.25 k_T seconds


@struct.dataclass
class GaitParams:
    """Decoded highly structured action: gains, trajectory shape and timing."""

    gains: ImpedanceGains
    control_points: jnp.ndarray  # (12, 2) scaled Bezier control points
    delta: jnp.ndarray  # stance sinusoid amplitude (m)
    k_t: jnp.ndarray  # timing ratio
    t_stance: jnp.ndarray  # T_st (s)
    t_swing: jnp.ndarray  # T_sw (s)


def scale_control_points(ratios: jnp.ndarray) -> jnp.ndarray:
    """Nominal control points scaled by the ten ratios c_k, shape (12, 2)."""
    return NOMINAL_CONTROL_POINTS * jnp.stack([ratios[_X_RATIO], ratios[_Z_RATIO]], axis=-1)


NUM_PARAMETERS = 16  # the highly structured action's planner parameters (`decode`)


def decode(action: jnp.ndarray, v_d: jnp.ndarray) -> GaitParams:
    """16 normalized actions in [0, 1] and the desired speed to planner parameters.

    Layout (the authors' code's): a0..a3 gains (k_r, k_th, b_r, b_th), a4 delta,
    a5..a14 Bezier ratios c_k = 0.5 a + 0.6, a15 k_T = a + 0.1.
    """
    points = scale_control_points(0.5 * action[5:15] + 0.6)
    k_t = action[15] + 0.1
    l_span = stance_half_stroke(points)
    return GaitParams(
        gains=decode_gains(action[0:4]),
        control_points=points,
        delta=DELTA_SCALE * action[4],
        k_t=k_t,
        t_stance=2.0 * l_span / v_d * k_t,
        t_swing=SWING_TIME_SCALE * k_t,
    )


def stance_half_stroke(points: jnp.ndarray) -> jnp.ndarray:
    """l_span = P0_x - C0_x with P0 the midpoint of C0 and C11."""
    return 0.5 * (points[0, 0] + points[-1, 0]) - points[0, 0]


def bezier(points: jnp.ndarray, s: jnp.ndarray):
    """Degree-11 Bezier point and derivative dB/ds at s in [0, 1]; s of any shape."""
    s = s[..., None]
    i = jnp.arange(DEGREE + 1)
    basis = _BINOMIAL * s**i * (1.0 - s) ** (DEGREE - i)
    j = jnp.arange(DEGREE)
    basis_d = _BINOMIAL_D * s**j * (1.0 - s) ** (DEGREE - 1 - j)
    position = basis @ points
    velocity = DEGREE * (basis_d @ (points[1:] - points[:-1]))
    return position, velocity


def stance(points: jnp.ndarray, delta: jnp.ndarray, t_stance: jnp.ndarray, s: jnp.ndarray):
    """Stance target (position, velocity) at s = t / T_st: sinusoid from C11 back to C0."""
    p0 = 0.5 * (points[0] + points[-1])
    l_span = p0[0] - points[0, 0]
    x = p0[0] + l_span * (1.0 - 2.0 * s)
    z = p0[1] - delta * jnp.sin(jnp.pi * s)
    x_dot = jnp.broadcast_to(-2.0 * l_span / t_stance, jnp.shape(s))
    z_dot = -jnp.pi * delta * jnp.cos(jnp.pi * s) / t_stance
    return jnp.stack([x, z], axis=-1), jnp.stack([x_dot, z_dot], axis=-1)


def leg_phases(phase: jnp.ndarray, offsets: np.ndarray = LEG_PHASE_OFFSETS) -> jnp.ndarray:
    """Each leg's stride fraction in [0, 1) from the clock's phase, shape (4,)."""
    return jnp.mod(phase + offsets, 1.0)


def learned_offsets(action: jnp.ndarray) -> jnp.ndarray:
    """The four legs' phase offsets from a learned gait's 3 extra actions in [0, 1]."""
    return jnp.concatenate([jnp.zeros(1), jnp.clip(action, 0.0, 1.0)])


def foot_targets(params: GaitParams, phase: jnp.ndarray, offsets: np.ndarray = LEG_PHASE_OFFSETS):
    """Desired foot positions and velocities (4, 2) in the hip frame at the clock's phase, the
    legs' phases set apart by `offsets` (a gait of `GAITS`; the trot by default)."""
    period = params.t_stance + params.t_swing
    t_leg = leg_phases(phase, offsets) * period
    in_stance = t_leg < params.t_stance
    s_stance = jnp.clip(t_leg / params.t_stance, 0.0, 1.0)
    s_swing = jnp.clip((t_leg - params.t_stance) / params.t_swing, 0.0, 1.0)
    p_st, v_st = stance(params.control_points, params.delta, params.t_stance, s_stance)
    p_sw, dp_sw = bezier(params.control_points, s_swing)
    v_sw = dp_sw / params.t_swing
    pick = in_stance[:, None]
    return jnp.where(pick, p_st, p_sw), jnp.where(pick, v_st, v_sw)


def advance_phase(
    phase: jnp.ndarray,
    period: jnp.ndarray,
    dt: float,
    front_left_touchdown: jnp.ndarray,
) -> jnp.ndarray:
    """The clock one control step later: phase += dt / T (mod 1), reset by a late FL touchdown."""
    advanced = phase + dt / period
    resync = front_left_touchdown & (advanced > RESYNC_FRACTION)
    return jnp.where(resync, 0.0, jnp.mod(advanced, 1.0))


def initial_phase(params: GaitParams) -> jnp.ndarray:
    """Start with FL/BR at mid-stance, so the first targets lie near the standing feet."""
    return 0.5 * params.t_stance / (params.t_stance + params.t_swing)


def reference_action() -> jnp.ndarray:
    """A hand-set 16-value action close to the authors' trained actor decoded at v_d = 3 m/s.

    k_r 9840 N/m, k_th 290 N*m/rad, b_r 263 N*s/m, b_th 12.7 N*m*s/rad, delta 0.02 m, l_span
    0.18 m (c0 = c6 = 0.9), feet 0.375 m below the hips in stance (c9 = 0.75), nominal swing shape
    (other ratios 1), k_T 1.1 (T_st 0.13 s, T_sw 0.275 s at 3 m/s). It trots without learning at
    1-5 m/s (tests/test_env.py; `benchmarks/trot_stability.py` prints the grid).
    """
    a = jnp.full(16, 0.8)  # ratio 0.5 a + 0.6 = 1
    gains = jnp.array([9840.0 / 5000.0, 290.0 / 100.0, 263.0 / 200.0, 12.7 / 8.0])
    a = a.at[0:4].set((gains - 0.01) / 3.0)
    a = a.at[4].set(0.5)  # delta
    a = a.at[5].set(0.6).at[11].set(0.6)  # c0, c6
    a = a.at[14].set(0.3)  # c9
    return a.at[15].set(1.0)  # k_T
