"""How much joint torque TD3's exploration noise makes through each structured box, next to the
direct policy's 100 sigma N*m (no stepping, no learning).

At the 'stand' keyframe at rest (feet under the hips, the box's middle gains, zero velocity
targets), N(0, sigma) noise is added to the 20 actions and clipped to [-1, 1], as
`agents.td3.explore` does; `policies.decode_structured` decodes each draw and its torque law is
evaluated at the keyframe's q with qd = 0. The rms over the draws of the torque's departure from
the noise-free one is reported for the hips, the knees and all 8 joints, and a bisection finds the
sigma at which each equals the direct policy's torque noise at `--direct-sigma` (10 N*m at 0.1).
The same draws serve every sigma, so the rms is a smooth function of sigma.

    python benchmarks/structured_torque_noise.py --sigma 0.1 --draws 20000
"""

import argparse
from collections.abc import Sequence

import jax
import jax.numpy as jnp
import numpy as np

from mjx_quad.errors import exit_bad_input, exit_unless_path_kind
from mjx_quad.run.measuring import environment_info, write_json
from mjx_quad.sim import policies, robot
from mjx_quad.sim.controllers import impedance, kinematics

JOINTS = {"hip": slice(0, None, 2), "knee": slice(1, None, 2), "all": slice(None)}


def parse_args(argv: Sequence[str] | None = None) -> argparse.Namespace:
    """--sigma, --direct-sigma, --draws, --seed and --out."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--sigma", type=float, default=0.1, help="action noise std to report")
    p.add_argument(
        "--direct-sigma",
        type=float,
        default=0.1,
        help="the direct policy's noise std whose torque noise (100 sigma N*m) is matched",
    )
    p.add_argument("--draws", type=int, default=20_000, help="noise draws")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", default="results/structured_torque_noise.json")
    args = p.parse_args(argv)
    if not 0 < args.sigma <= 1 or not 0 < args.direct_sigma <= 1:
        exit_bad_input("--sigma and --direct-sigma must lie in (0, 1]")
    if args.draws < 100:
        exit_bad_input(f"--draws must be at least 100, got {args.draws}")
    return args


def stand_q() -> np.ndarray:
    """The 'stand' keyframe's 8 leg angles."""
    return robot.standing_qpos(robot.load_model(robot.PhysicsConfig()))[robot.LEG_JOINTS]


def stand_values(box: policies.StructuredBox) -> np.ndarray:
    """The 20 values of the noise-free action: each foot where the keyframe has it, zero velocity
    targets, the middle of each gain range."""
    feet = np.asarray(kinematics.foot_position(stand_q().reshape(robot.NUM_LEGS, 2)))
    foot = np.concatenate([feet, np.zeros_like(feet)], axis=1).reshape(-1)
    gains = [np.mean(r) for r in (box.k_r, box.k_theta, box.b_r, box.b_theta)]
    return np.concatenate([foot, gains])


def rms_torque_fn(decode, box_index: int, action: np.ndarray, noise: np.ndarray):
    """sigma -> rms (8,) over the draws of tau(clip(action + sigma noise)) - tau(action) at the
    keyframe at rest, jitted."""
    q, qd = jnp.asarray(stand_q()), jnp.zeros(robot.NUM_JOINTS)

    def torque(a):
        return decode(jnp.clip(a, -1.0, 1.0), 1.0, 0.0, box_index)[0](q, qd)

    @jax.jit
    def rms(sigma):
        base = torque(jnp.asarray(action))
        tau = jax.vmap(torque)(action + sigma * noise)
        return jnp.sqrt(jnp.mean((tau - base) ** 2, axis=0))

    return rms


def joint_rms(per_joint: np.ndarray) -> dict[str, float]:
    """rms over the hips, the knees and all 8 joints of per-joint rms values."""
    return {k: float(np.sqrt(np.mean(np.asarray(per_joint)[s] ** 2))) for k, s in JOINTS.items()}


def matching_sigma(rms, joints: str, target: float, steps: int = 40) -> float | None:
    """The sigma in (0, 1] whose rms torque of `joints` equals `target` (None: 1 falls short)."""
    low, high = 0.0, 1.0
    if joint_rms(rms(high))[joints] < target:
        return None
    for _ in range(steps):
        mid = 0.5 * (low + high)
        low, high = (mid, high) if joint_rms(rms(mid))[joints] < target else (low, mid)
    return 0.5 * (low + high)


def measure(sigma: float, direct_sigma: float, draws: int, seed: int) -> dict:
    """One record per policy and box: the values acted at, rms torques at sigma, matching sigmas."""
    records = {}
    direct_noise = np.asarray(jax.random.normal(jax.random.key(seed), (draws, 8)))
    direct = rms_torque_fn(policies.decode_direct, 0, np.zeros(8, np.float32), direct_noise)
    target = joint_rms(direct(direct_sigma))["all"]
    records["direct"] = {"rms_torque": joint_rms(direct(sigma)), "target_rms_torque": target}
    noise = np.asarray(jax.random.normal(jax.random.key(seed), (draws, 20)))
    for name, box in policies.STRUCTURED_BOXES.items():
        values = stand_values(box)
        action = box.action(values)
        rms = rms_torque_fn(
            policies.decode_structured, policies.structured_box_index(name), action, noise
        )
        records[f"structured, {name} box"] = {
            "box": {f: getattr(box, f) for f in box.__dataclass_fields__},
            "stand_values": values.tolist(),
            "rms_torque": joint_rms(rms(sigma)),
            "matching_sigma": {j: matching_sigma(rms, j, target) for j in JOINTS},
        }
    return records


def main(argv: Sequence[str] | None = None) -> None:
    args = parse_args(argv)
    exit_unless_path_kind("--out", args.out, "file")
    records = measure(args.sigma, args.direct_sigma, args.draws, args.seed)
    target = records["direct"]["target_rms_torque"]
    write_json(
        {"settings": vars(args), "torque_limit": impedance.TORQUE_LIMIT, "policies": records}
        | environment_info(),
        args.out,
    )
    print(f"full results in {args.out}; {args.draws} draws at the 'stand' keyframe at rest")
    print(
        f"| policy | rms torque at sigma {args.sigma:g}: hip / knee / all (N*m) | sigma giving "
        f"{target:.1f} N*m (the direct policy at {args.direct_sigma:g}): hip / knee / all |"
    )
    print("|---|---|---|")
    for name, r in records.items():
        t = r["rms_torque"]
        m = r.get("matching_sigma")
        match = " / ".join("—" if m[j] is None else f"{m[j]:.3f}" for j in JOINTS) if m else "—"
        print(f"| {name} | {t['hip']:.1f} / {t['knee']:.1f} / {t['all']:.1f} | {match} |")
