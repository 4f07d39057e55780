"""The structured policy's action box (docs/MODEL.md §4): every corner of the stable box is a usable
controller at the default physics, and the same check fails at most corners of the wide one.

A case is one constant action held for 3 s (300 control steps) from the 'stand' keyframe, early
stop off. It passes when the robot never falls (`metrics["fallen"]`: |pitch| > 1 rad or torso
height < 0.3 m, the env's limits), its physics stays finite (`state.nonfinite` never raised) and
it does not chatter: the rms of the 8 joint speeds over the last second stays under 1 rad/s.
Settled stands stay under 0.6 rad/s (the extended stance rocks slowly at 0.597); a leg whose
torque, held for the 0.01 s step, over-damps it flips its speed's sign every step, at 1.4-3.9 rad/s
rms in the cases measured (the wide box's, and b_r = 350 N*s/m in the crouch).

Cases, each at the 16 corners of the four gains (k_r, k_theta, b_r, b_theta):
  (a) feet under the hips at the keyframe's height (x_d = 0, z_d = -0.400 m), zero velocities;
  (b) the foot position ends, zero velocities: all feet at the top of the z range (crouch) and at
      its bottom (extended); the trot's double support with FL/BR at the front end of x and FR/BL
      at the back end, at both z ends; the swing pose, FL/BR extended and FR/BL lifted to the
      top of z (a free leg), with x = 0 and with x at its ends;
  (c) the velocity ends, feet under the hips: x_dot_d = +-foot_speed, z_dot_d = +-foot_speed. A
      constant velocity target on a foot that cannot follow it is a constant force b v; where its
      torque at the stand exceeds the 100 N*m motor limit it is a command for full torque, not a
      stand, and the robot may collapse. The test asserts finite physics at all of them and the
      stand at every one whose damping torque is within the limit.

All cases of both boxes run in one vmapped rollout (the box is a traced env setting).
"""

import itertools

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from mjx_quad.sim import policies, robot
from mjx_quad.sim.controllers import impedance, kinematics
from mjx_quad.sim.env import EnvConfig, QuadrupedEnv, VelocitySchedule

SECONDS = 3.0
CHATTER_RMS = 1.0  # rad/s: joint-speed rms over the last second
WIDE_FAILURES_AT_LEAST = 12  # of the wide box's 16 gain corners in case (a) (measured: 13)

_ENV = EnvConfig(policy="structured", early_stop=False)


def _stand_q() -> np.ndarray:
    return robot.standing_qpos(robot.load_model(_ENV.physics))[robot.LEG_JOINTS]


def _stand_foot_z() -> float:
    """The keyframe's feet in the hip frame: x = 0, z = -0.400 m."""
    feet = np.asarray(kinematics.foot_position(_stand_q().reshape(robot.NUM_LEGS, 2)))
    assert np.allclose(feet[:, 0], 0.0, atol=1e-6)
    return float(feet[0, 1])


def _values(feet, gains) -> np.ndarray:
    """20 physical values: (x, z, x_dot, z_dot) per leg (one row for all, or four), then gains."""
    feet = np.broadcast_to(np.asarray(feet, np.float64), (robot.NUM_LEGS, 4))
    return np.concatenate([feet.reshape(-1), np.asarray(gains, np.float64)])


def _diagonal(fl_br, fr_bl) -> list:
    """Per-leg rows for the trot's pairs, in the robot's order FL, FR, BL, BR."""
    return [fl_br, fr_bl, fr_bl, fl_br]


def cases(box: policies.StructuredBox) -> dict[str, list[np.ndarray]]:
    """Case name -> the 16 gain corners' physical values (module docstring)."""
    corners = list(itertools.product(box.k_r, box.k_theta, box.b_r, box.b_theta))
    (x_back, x_front), (z_low, z_high), speed = box.foot_x, box.foot_z, box.foot_speed
    stand_z = _stand_foot_z()
    poses = {
        "a: feet under the hips": (0.0, stand_z, 0.0, 0.0),
        "b: crouch": (0.0, z_high, 0.0, 0.0),
        "b: extended": (0.0, z_low, 0.0, 0.0),
        "b: double support, z low": _diagonal((x_front, z_low, 0, 0), (x_back, z_low, 0, 0)),
        "b: double support, z high": _diagonal((x_front, z_high, 0, 0), (x_back, z_high, 0, 0)),
        "b: swing": _diagonal((0.0, z_low, 0, 0), (0.0, z_high, 0, 0)),
        "b: swing, x ends": _diagonal((x_front, z_low, 0, 0), (x_back, z_high, 0, 0)),
        "c: x_dot +": (0.0, stand_z, speed, 0.0),
        "c: x_dot -": (0.0, stand_z, -speed, 0.0),
        "c: z_dot +": (0.0, stand_z, 0.0, speed),
        "c: z_dot -": (0.0, stand_z, 0.0, -speed),
    }
    return {name: [_values(feet, g) for g in corners] for name, feet in poses.items()}


def damping_torque(values: np.ndarray) -> float:
    """max |tau| over the joints of the velocity targets' damping force alone, J^T (b_r r_dot_d,
    b_theta theta_dot_d), at the keyframe at rest, before the motor limit."""
    foot = values[:16].reshape(robot.NUM_LEGS, 4)
    target = impedance.target_from_cartesian(jnp.asarray(foot[:, :2]), jnp.asarray(foot[:, 2:]))
    gains = impedance.ImpedanceGains(0.0, 0.0, values[18], values[19])
    q = jnp.asarray(_stand_q().reshape(robot.NUM_LEGS, 2))
    tau = impedance.torque(q, jnp.zeros_like(q), target, gains, torque_limit=jnp.inf)
    return float(jnp.max(jnp.abs(tau)))


def _rollouts(actions: np.ndarray, boxes: np.ndarray) -> dict[str, np.ndarray]:
    env = QuadrupedEnv(_ENV)
    steps = round(SECONDS / env.control_dt)
    last_second = round(1.0 / env.control_dt)

    def rollout(action, box):
        settings = env.default_settings().replace(structured_box=box)
        state = env.reset(
            jax.random.key(0), velocity=VelocitySchedule.constant(1.0), settings=settings
        )

        def body(state, _):
            state = env.step(state, action)
            qpos = state.data.qpos
            per_step = (
                state.data.qvel[robot.LEG_JOINTS],
                qpos[robot.ROOT_Z],
                jnp.abs(qpos[robot.ROOT_PITCH]),
                state.metrics["fallen"] > 0,
                state.nonfinite,
            )
            return state, per_step

        qd, height, pitch, fallen, nonfinite = jax.lax.scan(body, state, None, length=steps)[1]
        return {
            "rms": jnp.sqrt(jnp.mean(qd[-last_second:] ** 2)),
            "min_height": jnp.min(height),
            "max_pitch": jnp.max(pitch),
            "fallen": jnp.any(fallen),
            "nonfinite": jnp.any(nonfinite),
        }

    return jax.device_get(jax.jit(jax.vmap(rollout))(jnp.asarray(actions), jnp.asarray(boxes)))


@pytest.fixture(scope="module")
def outcomes() -> dict[tuple[str, str], list[dict]]:
    """(box, case) -> one record per gain corner: values, rms, min_height, max_pitch, fallen,
    nonfinite. The stable box's cases and the wide box's case (a), in one program."""
    wanted = {"stable": None, "wide": ("a: feet under the hips",)}
    keys, values, actions, boxes = [], [], [], []
    for box_name, names in wanted.items():
        box = policies.STRUCTURED_BOXES[box_name]
        for name, rows in cases(box).items():
            if names is None or name in names:
                for row in rows:
                    keys.append((box_name, name))
                    values.append(row)
                    actions.append(box.action(row))
                    boxes.append(policies.structured_box_index(box_name))
    out = _rollouts(np.stack(actions), np.asarray(boxes, np.int32))
    records: dict[tuple[str, str], list[dict]] = {}
    for i, key in enumerate(keys):
        record = {name: out[name][i].item() for name in out} | {"values": values[i]}
        records.setdefault(key, []).append(record)
    return records


def _fails(record: dict) -> bool:
    return record["fallen"] or record["nonfinite"] or record["rms"] >= CHATTER_RMS


def _describe(name: str, record: dict) -> str:
    gains = ", ".join(f"{g:g}" for g in record["values"][16:])
    return (
        f"{name} at gains ({gains}): rms {record['rms']:.3f} rad/s, min height "
        f"{record['min_height']:.3f} m, max |pitch| {record['max_pitch']:.3f} rad, fallen "
        f"{record['fallen']}, non-finite {record['nonfinite']}"
    )


def test_box_action_inverts_the_decoders_map():
    """decode_structured(box.action(values)) is the impedance law of those values; the box's
    lows, highs and middles are actions -1, 1 and 0; values outside the box are refused."""
    rng = np.random.default_rng(0)
    for index, box in enumerate(policies.STRUCTURED_BOXES.values()):
        low, high = box.bounds().astype(np.float64)
        np.testing.assert_allclose(box.action(low), -1.0)
        np.testing.assert_allclose(box.action(high), 1.0)
        np.testing.assert_allclose(box.action((low + high) / 2), 0.0, atol=1e-6)
        with pytest.raises(ValueError, match="outside the structured box"):
            box.action(high + (high - low) * 0.01)
        values = rng.uniform(low, high, (64, 20))
        foot = values[:, :16].reshape(64, robot.NUM_LEGS, 4)
        values = values[np.all(np.hypot(foot[..., 0], foot[..., 1]) < 0.55, axis=1)][:8]
        q = rng.uniform([-0.8, 0.5], [0.8, 2.0], (robot.NUM_LEGS, 2))
        qd = rng.uniform(-3.0, 3.0, (robot.NUM_LEGS, 2))
        for row in values:
            law, _ = policies.decode_structured(jnp.asarray(box.action(row)), 1.0, 0.0, index)
            foot = row[:16].reshape(robot.NUM_LEGS, 4)
            target = impedance.target_from_cartesian(jnp.asarray(foot[:, :2]), foot[:, 2:])
            expected = impedance.torque(q, qd, target, impedance.ImpedanceGains(*row[16:]))
            got = law(jnp.asarray(q.reshape(-1)), jnp.asarray(qd.reshape(-1)))
            np.testing.assert_allclose(got, np.asarray(expected).reshape(-1), atol=2e-3)


@pytest.mark.slow
def test_stable_box_stands_at_every_gain_corner_and_foot_position_end(outcomes):
    """Cases (a) and (b): no fall, no chatter, finite physics at all 16 gain corners of each."""
    failures = [
        _describe(name, record)
        for (box, name), records in outcomes.items()
        if box == "stable" and name[0] in "ab"
        for record in records
        if _fails(record)
    ]
    assert not failures, "\n".join(failures)


@pytest.mark.slow
def test_stable_box_velocity_ends_stand_where_their_damping_torque_fits_the_motor(outcomes):
    """Case (c): finite physics at all 64; no fall and no chatter at every corner whose damping
    torque at the stand (`damping_torque`) is within the motor limit, which is half of them
    (b_theta low for x_dot, b_r low for z_dot)."""
    records = [
        (name, record)
        for (box, name), rows in outcomes.items()
        if box == "stable" and name.startswith("c:")
        for record in rows
    ]
    assert len(records) == 64
    assert not any(record["nonfinite"] for _, record in records)
    within = [
        (name, record)
        for name, record in records
        if damping_torque(record["values"]) <= impedance.TORQUE_LIMIT
    ]
    assert len(within) == 32
    failures = [_describe(name, record) for name, record in within if _fails(record)]
    assert not failures, "\n".join(failures)


@pytest.mark.slow
def test_wide_box_falls_or_chatters_at_most_gain_corners(outcomes):
    """The same check as case (a) can fail: the wide box's gain corners (k_r 50 N/m lets a leg
    collapse, b_r 2 N*s/m leaves it undamped, b_r 602 N*s/m chatters) fall or chatter at most."""
    records = outcomes[("wide", "a: feet under the hips")]
    failing = [record for record in records if _fails(record)]
    assert len(failing) >= WIDE_FAILURES_AT_LEAST, "\n".join(
        _describe("wide (a)", record) for record in records
    )


def test_torque_noise_benchmark_matches_the_direct_policy():
    """benchmarks/structured_torque_noise.py: the direct policy's noise is 100 sigma N*m, and each
    box's matching sigma gives that rms torque over the 8 joints."""
    from mjx_quad.analysis import structured_box_noise as noise

    records = noise.measure(0.1, 0.1, 2000, 0)
    assert records["direct"]["target_rms_torque"] == pytest.approx(10.0, rel=0.05)
    assert records["structured, wide box"]["rms_torque"]["knee"] > 30.0
    for name, box in policies.STRUCTURED_BOXES.items():
        record = records[f"structured, {name} box"]
        sigma = record["matching_sigma"]["all"]
        assert 0.0 < sigma < 0.1
        draws = np.asarray(jax.random.normal(jax.random.key(0), (2000, 20)))
        rms = noise.rms_torque_fn(
            policies.decode_structured,
            policies.structured_box_index(name),
            box.action(noise.stand_values(box)),
            draws,
        )
        target = records["direct"]["target_rms_torque"]
        assert noise.joint_rms(rms(sigma))["all"] == pytest.approx(target, rel=1e-3)
