"""The paper's three action spaces and a residual one, as decoders from a normalized action to
joint torques (the residual policy: the trot planner's targets plus a TD3 actor's corrections).

One registry, `POLICIES`, maps a policy name to its action size, action range, output names, actor
input and decoder (docs/MODEL.md §4). A decoder takes the action, the desired speed v_d, the gait
clock's phase, the structured policy's box (an index into `STRUCTURED_BOXES`, possibly traced;
the other policies ignore it) and the member of a padded policy (below; the others ignore it),
and returns a torque law `(q_legs, qd_legs) -> tau` plus the gait period (None for policies
without a clock). The env evaluates the torque law once per control step, or at every physics
step with the targets held.

A padded policy, named by its members joined with "+" ("direct+structured"), is several policies
of one actor input as one action space of the widest member's size: a member's action is the
first entries, the rest masked to zero (`PolicySpec.action_mask`), and a traced member index
picks the decoder. The study trains the direct and structured policies in one program this way.
"""

import dataclasses
import functools
from collections.abc import Callable

import jax
import jax.numpy as jnp
import numpy as np

from mjx_quad.sim.controllers import impedance, planner
from mjx_quad.sim.robot import LEGS, NUM_JOINTS, NUM_LEGS

TorqueLaw = Callable[[jnp.ndarray, jnp.ndarray], jnp.ndarray]
Decoder = Callable[..., tuple[TorqueLaw, jnp.ndarray | None]]

MAX_REACH = 0.56  # m: r_des is clipped here, just short of l1 + l2 = 0.566
RESIDUAL_ACTIONS = 2 * NUM_LEGS  # the residual policy's foot-position corrections (x, z per leg)
RESIDUAL_BOUND = 0.05  # m: the corrections' bound, `task.residual_bound`'s default
RESIDUAL_INITIAL_LIMIT = 0.98  # |u| of its starting planner actions: a = 0.99 for a reference 1


@dataclasses.dataclass(frozen=True)
class StructuredBox:
    """The structured policy's action box: each output u in [-1, 1] maps linearly onto its range.

    Foot targets are in the hip frame (m, m/s); gains in SI units, shared by the four legs.
    """

    foot_x: tuple[float, float]  # x_d (m)
    foot_z: tuple[float, float]  # z_d (m)
    foot_speed: float  # x_dot_d and z_dot_d in [-foot_speed, foot_speed] (m/s)
    k_r: tuple[float, float]  # N/m
    k_theta: tuple[float, float]  # N*m/rad
    b_r: tuple[float, float]  # N*s/m
    b_theta: tuple[float, float]  # N*m*s/rad

    def bounds(self) -> np.ndarray:
        """(2, 20) lows and highs in the action's order: per leg (x, z, x_dot, z_dot), gains."""
        speed = (-self.foot_speed, self.foot_speed)
        foot = [self.foot_x, self.foot_z, speed, speed] * NUM_LEGS
        gains = [self.k_r, self.k_theta, self.b_r, self.b_theta]
        return np.array(foot + gains, np.float32).T

    def action(self, values) -> np.ndarray:
        """The action that `decode_structured` maps onto `values` (..., 20: per leg x, z, x_dot,
        z_dot, then the 4 gains; SI units), u = 2 (value - low) / (high - low) - 1; values
        outside the box raise ValueError."""
        low, high = self.bounds().astype(np.float64)
        u = 2.0 * (np.asarray(values, np.float64) - low) / (high - low) - 1.0
        if np.any(np.abs(u) > 1.0 + 1e-6):
            raise ValueError(f"values outside the structured box {self}")
        return np.clip(u, -1.0, 1.0).astype(np.float32)


def _gain_range(scale: float) -> tuple[float, float]:
    """The highly structured policy's gain range, scale * (3 a + 0.01) for a in [0, 1]."""
    return (0.01 * scale, 3.01 * scale)


# `task.structured_box` picks one (docs/MODEL.md §4). stable: held constant, every corner of its
# gains with the feet at the ends of their ranges stands the robot without chattering
# (tests/test_structured_box.py; docs/DESIGN_CHOICES.md says why each range ends where it does);
# wide: the highly structured policy's gain ranges and a 6 m/s foot speed, whose corners collapse
# or chatter.
STRUCTURED_BOXES = {
    "stable": StructuredBox(
        foot_x=(-0.25, 0.25),
        foot_z=(-0.50, -0.33),
        foot_speed=3.0,
        k_r=(2000.0, 12000.0),
        k_theta=(20.0, 200.0),
        b_r=(50.0, 300.0),
        b_theta=(1.0, 15.0),
    ),
    "wide": StructuredBox(
        foot_x=(-0.35, 0.35),
        foot_z=(-0.55, -0.25),
        foot_speed=6.0,
        k_r=_gain_range(impedance.GAIN_SCALES[0]),
        k_theta=_gain_range(impedance.GAIN_SCALES[1]),
        b_r=_gain_range(impedance.GAIN_SCALES[2]),
        b_theta=_gain_range(impedance.GAIN_SCALES[3]),
    ),
}
STRUCTURED_BOX_NAMES = tuple(STRUCTURED_BOXES)
# (boxes, 2, 20): a traced box index picks its lows and highs
_STRUCTURED_BOUNDS = np.stack([box.bounds() for box in STRUCTURED_BOXES.values()])
_STRUCTURED_BOUNDS.setflags(write=False)


def structured_box_index(name: str) -> int:
    """The index of a structured box by name (what the env's settings carry), or one error."""
    if name not in STRUCTURED_BOXES:
        raise ValueError(
            f"unknown structured box {name!r}: choose one of {', '.join(STRUCTURED_BOX_NAMES)}"
        )
    return STRUCTURED_BOX_NAMES.index(name)


@dataclasses.dataclass(frozen=True)
class PolicySpec:
    """Everything that differs between the policies."""

    name: str
    action_low: float  # actions live in [action_low, 1]
    action_names: tuple[str, ...]  # one per output, in the action's order
    actor_input: str  # "observation" (26 values; 28 if observes_phase) or "velocity" (v_d alone)
    decode: Decoder
    members: tuple["PolicySpec", ...] = ()  # a padded policy's members, in index order
    # the actor's starting action (a TD3 actor's last layer is set to give it), or None
    initial_action: Callable[[], np.ndarray] | None = None
    # the observation ends with (sin 2 pi phi, cos 2 pi phi) of the gait clock's phase phi
    observes_phase: bool = False
    # the random phase draws only the last this many outputs, the others held at initial_action
    # (None: it draws every output)
    random_outputs: int | None = None

    @property
    def action_size(self) -> int:
        """Outputs of the actor."""
        return len(self.action_names)

    def random_phase_action(self, uniform: jnp.ndarray) -> jnp.ndarray:
        """A random-phase action from `uniform` draws in [-1, 1] (..., action_size): the draws
        themselves, or with `random_outputs` set, the initial action with its last
        `random_outputs` entries drawn (the residual policy walks the planner's trot while its
        corrections explore)."""
        if self.random_outputs is None:
            return uniform
        drawn = np.arange(self.action_size) >= self.action_size - self.random_outputs
        return jnp.where(drawn, uniform, jnp.asarray(self.initial_action()))

    def action_mask(self, member: jnp.ndarray | int = 0) -> jnp.ndarray:
        """(action_size,) float32: 1 where `member`'s action has an entry (a padded policy's
        member index, possibly traced), else 0; all ones for a policy of one member."""
        if not self.members:
            return jnp.ones(self.action_size, jnp.float32)
        sizes = jnp.array([m.action_size for m in self.members])
        return (jnp.arange(self.action_size) < sizes[member]).astype(jnp.float32)


def _rescale(u: jnp.ndarray, low: float, high: float) -> jnp.ndarray:
    return low + 0.5 * (u + 1.0) * (high - low)


def _impedance_law(target: impedance.PolarTarget, gains: impedance.ImpedanceGains) -> TorqueLaw:
    target = target.replace(r=jnp.minimum(target.r, MAX_REACH))

    def law(q: jnp.ndarray, qd: jnp.ndarray) -> jnp.ndarray:
        tau = impedance.torque(q.reshape(NUM_LEGS, 2), qd.reshape(NUM_LEGS, 2), target, gains)
        return tau.reshape(NUM_JOINTS)

    return law


def decode_direct(action: jnp.ndarray, v_d: jnp.ndarray, phase: jnp.ndarray, box=0, member=0):
    """Direct policy: 8 actions in [-1, 1] are joint torques / 100 N*m."""
    torque = impedance.TORQUE_LIMIT * jnp.clip(action, -1.0, 1.0)
    return (lambda q, qd: torque), None


def decode_structured(action: jnp.ndarray, v_d: jnp.ndarray, phase: jnp.ndarray, box=0, member=0):
    """Structured policy: per leg (x, z, x_dot, z_dot), then 4 shared gains; all in [-1, 1],
    mapped onto the ranges of `STRUCTURED_BOXES` entry `box` (an index, possibly traced)."""
    low, high = jnp.asarray(_STRUCTURED_BOUNDS)[box]
    values = _rescale(jnp.clip(action, -1.0, 1.0), low, high)
    foot = values[: 4 * NUM_LEGS].reshape(NUM_LEGS, 4)
    gains = impedance.ImpedanceGains(*values[4 * NUM_LEGS :])
    target = impedance.target_from_cartesian(foot[:, 0:2], foot[:, 2:4])
    return _impedance_law(target, gains), None


def decode_highly_structured(
    action: jnp.ndarray,
    v_d: jnp.ndarray,
    phase: jnp.ndarray,
    box=0,
    member=0,
    gait: str = "trot",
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


def decode_residual(
    action: jnp.ndarray,
    v_d: jnp.ndarray,
    phase: jnp.ndarray,
    box=0,
    member=0,
    gait: str = "trot",
    bound: float = RESIDUAL_BOUND,
):
    """Residual policy: the highly structured policy's actions as u in [-1, 1], a = (u + 1) / 2
    (the 16 planner parameters, then a learned gait's offsets), then per leg (x, z) residuals in
    [-1, 1] times `bound` metres added to the planner's foot positions; the planner's gains."""
    n = len(action) - RESIDUAL_ACTIONS
    planner_action = 0.5 * (jnp.clip(action[:n], -1.0, 1.0) + 1.0)
    params = planner.decode(planner_action[: planner.NUM_PARAMETERS], v_d)
    if gait == planner.LEARNED_GAIT:
        offsets = planner.learned_offsets(planner_action[planner.NUM_PARAMETERS :])
    else:
        offsets = planner.GAITS[gait]
    position, velocity = planner.foot_targets(params, phase, offsets)
    residual = bound * jnp.clip(action[n:], -1.0, 1.0).reshape(NUM_LEGS, 2)
    target = impedance.target_from_cartesian(position + residual, velocity)
    return _impedance_law(target, params.gains), params.t_stance + params.t_swing


def residual_initial_action(planner_actions: int = planner.NUM_PARAMETERS) -> np.ndarray:
    """The residual policy's starting action: `planner.reference_action` (a learned gait's
    offsets the trot's) as u = 2 a - 1, kept within +-RESIDUAL_INITIAL_LIMIT (a tanh output
    reaches 1 only at infinity), and zero residuals."""
    offsets = planner.GAITS["trot"][1 : 1 + planner_actions - planner.NUM_PARAMETERS]
    with jax.ensure_compile_time_eval():  # constants even where called inside a trace
        reference = np.asarray(planner.reference_action())
    a = np.concatenate([reference, offsets])
    u = np.clip(2.0 * a - 1.0, -RESIDUAL_INITIAL_LIMIT, RESIDUAL_INITIAL_LIMIT)
    return np.concatenate([u, np.zeros(RESIDUAL_ACTIONS)]).astype(np.float32)


_LEG_NAMES = tuple(leg.upper() for leg in LEGS)
_GAIN_NAMES = ("k_r", "k_theta", "b_r", "b_theta")
DIRECT_NAMES = tuple(f"tau_{leg}_{joint}" for leg in _LEG_NAMES for joint in ("hip", "knee"))
STRUCTURED_NAMES = (
    *(f"{target}_{leg}" for leg in _LEG_NAMES for target in ("x", "z", "x_dot", "z_dot")),
    *_GAIN_NAMES,
)
HIGHLY_STRUCTURED_NAMES = (*_GAIN_NAMES, "delta", *(f"c_{k}" for k in range(1, 11)), "k_T")
LEARNED_OFFSET_NAMES = tuple(f"offset_{leg}" for leg in _LEG_NAMES[1:])
RESIDUAL_NAMES = tuple(f"d{axis}_{leg}" for leg in _LEG_NAMES for axis in ("x", "z"))

# the policies whose actions drive the trot planner: they have a gait clock and take `task.gait`
PLANNER_POLICIES = ("highly_structured", "residual")

POLICIES = {
    "direct": PolicySpec("direct", -1.0, DIRECT_NAMES, "observation", decode_direct),
    "structured": PolicySpec(
        "structured", -1.0, STRUCTURED_NAMES, "observation", decode_structured
    ),
    "highly_structured": PolicySpec(
        "highly_structured",
        0.0,
        HIGHLY_STRUCTURED_NAMES,
        "velocity",
        decode_highly_structured,
    ),
    "residual": PolicySpec(
        "residual",
        -1.0,
        HIGHLY_STRUCTURED_NAMES + RESIDUAL_NAMES,
        "observation",
        decode_residual,
        initial_action=residual_initial_action,
        observes_phase=True,
        random_outputs=RESIDUAL_ACTIONS,
    ),
}


def padded_policy(names: tuple[str, ...]) -> PolicySpec:
    """The padded policy of `names` (see the module docstring): the widest member's output
    names, the decoder of the member its traced index names. Members must share their action
    range and actor input and have no gait clock; anything else is one ValueError."""
    members = tuple(POLICIES[n] for n in names)
    widest = max(members, key=lambda m: m.action_size)
    if len(set(names)) != len(names) or len(names) < 2:
        raise ValueError(f"a padded policy needs two or more distinct members, got {names}")
    if set(PLANNER_POLICIES) & set(names) or any(
        (m.action_low, m.actor_input) != (widest.action_low, widest.actor_input) for m in members
    ):
        raise ValueError(
            f"{'+'.join(names)}: a padded policy's members must share their action range and "
            "actor input and have no gait clock"
        )

    def decode(action, v_d, phase, box=0, member=0):
        laws = [m.decode(action[: m.action_size], v_d, phase, box)[0] for m in members]

        def law(q: jnp.ndarray, qd: jnp.ndarray) -> jnp.ndarray:
            return jnp.stack([each(q, qd) for each in laws])[member]

        return law, None

    name = "+".join(names)
    return PolicySpec(
        name, widest.action_low, widest.action_names, widest.actor_input, decode, members
    )


def get_policy(name: str, gait: str = "trot", residual_bound: float = RESIDUAL_BOUND) -> PolicySpec:
    """The registry entry for a policy name, the highly structured and residual ones' decoders
    bound to the planner's `gait` (and three actions longer for the learned gait; the residual's
    also to its `residual_bound`, m), a padded policy for names joined by "+", or one clear
    error."""
    parts = tuple(name.split("+"))
    if len(parts) > 1 and all(p in POLICIES for p in parts):
        return padded_policy(parts)
    if name not in POLICIES:
        raise ValueError(f"unknown policy {name!r}: choose one of {', '.join(POLICIES)}")
    spec = POLICIES[name]
    if name not in PLANNER_POLICIES:
        return spec
    if gait not in planner.GAIT_NAMES:
        raise ValueError(f"unknown gait {gait!r}: choose one of {', '.join(planner.GAIT_NAMES)}")
    offsets = LEARNED_OFFSET_NAMES if gait == planner.LEARNED_GAIT else ()
    if name == "highly_structured":
        decode = functools.partial(decode_highly_structured, gait=gait)
        return dataclasses.replace(spec, action_names=spec.action_names + offsets, decode=decode)
    if not residual_bound > 0:
        raise ValueError(f"the residual bound must be > 0 m, got {residual_bound}")
    n = planner.NUM_PARAMETERS + len(offsets)
    return dataclasses.replace(
        spec,
        action_names=HIGHLY_STRUCTURED_NAMES + offsets + RESIDUAL_NAMES,
        decode=functools.partial(decode_residual, gait=gait, bound=residual_bound),
        initial_action=functools.partial(residual_initial_action, n),
    )
