"""The three action spaces of the paper as decoders from a normalized action to joint torques.

One registry, `POLICIES`, maps a policy name to its action size, action range, actor input and
decoder (docs/MODEL.md §4). A decoder takes the action, the desired speed v_d and the gait clock's
phase, and returns a torque law `(q_legs, qd_legs) -> tau` plus the gait period (None for
policies without a clock). The env evaluates the torque law once per control step, or at every
physics step with the targets held.
"""

import dataclasses
import functools
from collections.abc import Callable

import jax.numpy as jnp

from mjx_quad.controllers import impedance, planner
from mjx_quad.robot import NUM_JOINTS, NUM_LEGS

TorqueLaw = Callable[[jnp.ndarray, jnp.ndarray], jnp.ndarray]
Decoder = Callable[[jnp.ndarray, jnp.ndarray, jnp.ndarray], tuple[TorqueLaw, jnp.ndarray | None]]

# Structured policy bounds on the desired foot state (hip frame); see docs/DESIGN_CHOICES.md.
FOOT_X_RANGE = (-0.35, 0.35)  # m
FOOT_Z_RANGE = (-0.55, -0.25)  # m
FOOT_SPEED_LIMIT = 6.0  # m/s: stance at 5 m/s needs -5 m/s
MAX_REACH = 0.56  # m: r_des is clipped here, just short of l1 + l2 = 0.566


@dataclasses.dataclass(frozen=True)
class PolicySpec:
    """Everything that differs between the three policies."""

    name: str
    action_size: int
    action_low: float  # actions live in [action_low, 1]
    actor_input: str  # "observation" (26 values) or "velocity" (v_d alone)
    decode: Decoder


def _rescale(u: jnp.ndarray, low: float, high: float) -> jnp.ndarray:
    return low + 0.5 * (u + 1.0) * (high - low)


def _impedance_law(target: impedance.PolarTarget, gains: impedance.ImpedanceGains) -> TorqueLaw:
    target = target.replace(r=jnp.minimum(target.r, MAX_REACH))

    def law(q: jnp.ndarray, qd: jnp.ndarray) -> jnp.ndarray:
        tau = impedance.torque(q.reshape(NUM_LEGS, 2), qd.reshape(NUM_LEGS, 2), target, gains)
        return tau.reshape(NUM_JOINTS)

    return law


def decode_direct(action: jnp.ndarray, v_d: jnp.ndarray, phase: jnp.ndarray):
    """Direct policy: 8 actions in [-1, 1] are joint torques / 100 N*m."""
    torque = impedance.TORQUE_LIMIT * jnp.clip(action, -1.0, 1.0)
    return (lambda q, qd: torque), None


def decode_structured(action: jnp.ndarray, v_d: jnp.ndarray, phase: jnp.ndarray):
    """Structured policy: per leg (x, z, x_dot, z_dot), then 4 shared gains; all in [-1, 1]."""
    action = jnp.clip(action, -1.0, 1.0)
    foot = action[: 4 * NUM_LEGS].reshape(NUM_LEGS, 4)
    position = jnp.stack(
        [_rescale(foot[:, 0], *FOOT_X_RANGE), _rescale(foot[:, 1], *FOOT_Z_RANGE)], axis=-1
    )
    velocity = FOOT_SPEED_LIMIT * foot[:, 2:4]
    gains = impedance.decode_gains(0.5 * (action[16:20] + 1.0))
    return _impedance_law(impedance.target_from_cartesian(position, velocity), gains), None


def decode_highly_structured(
    action: jnp.ndarray, v_d: jnp.ndarray, phase: jnp.ndarray, gait: str = "trot"
):
    """Highly structured policy: 16 planner parameters in [0, 1] -> gait planner (the trot by
    default, `planner.GAITS`; for the learned gait three more actions are the legs' phase
    offsets) -> impedance."""
    n = planner.NUM_PARAMETERS
    params = planner.decode(jnp.clip(action[:n], 0.0, 1.0), v_d)
    if gait == planner.LEARNED_GAIT:
        offsets = planner.learned_offsets(action[n : n + planner.LEARNED_OFFSET_ACTIONS])
    else:
        offsets = planner.GAITS[gait]
    position, velocity = planner.foot_targets(params, phase, offsets)
    law = _impedance_law(impedance.target_from_cartesian(position, velocity), params.gains)
    return law, params.t_stance + params.t_swing


POLICIES = {
    "direct": PolicySpec("direct", 8, -1.0, "observation", decode_direct),
    "structured": PolicySpec("structured", 20, -1.0, "observation", decode_structured),
    "highly_structured": PolicySpec(
        "highly_structured", planner.NUM_PARAMETERS, 0.0, "velocity", decode_highly_structured
    ),
}


def get_policy(name: str, gait: str = "trot") -> PolicySpec:
    """The registry entry for a policy name, the highly structured one's decoder bound to the
    planner's `gait` (and three actions longer for the learned gait), or one clear error."""
    if name not in POLICIES:
        raise ValueError(f"unknown policy {name!r}: choose one of {', '.join(POLICIES)}")
    spec = POLICIES[name]
    if name != "highly_structured":
        return spec
    if gait not in planner.GAIT_NAMES:
        raise ValueError(f"unknown gait {gait!r}: choose one of {', '.join(planner.GAIT_NAMES)}")
    extra = planner.LEARNED_OFFSET_ACTIONS if gait == planner.LEARNED_GAIT else 0
    decode = functools.partial(decode_highly_structured, gait=gait)
    return dataclasses.replace(spec, action_size=spec.action_size + extra, decode=decode)
