"""The planar quadruped model: loading, physics options and index constants (docs/MODEL.md §1)."""

import dataclasses
import os
from pathlib import Path

import mujoco
import numpy as np

from mjx_quad.errors import ModelError

DEFAULT_XML = Path(__file__).resolve().parents[2] / "xml" / "planar_quadruped.xml"

LEGS = ("fl", "fr", "bl", "br")
NUM_LEGS = 4
NUM_JOINTS = 8  # hip and knee per leg, in LEGS order
TORSO_BODY = "torso"
FOOT_RADIUS = 0.03
GRAVITY = 9.81

# qpos/qvel layout: rootx, rootz, rooty (pitch), then (hip, knee) for FL, FR, BL, BR.
ROOT_X, ROOT_Z, ROOT_PITCH = 0, 1, 2
LEG_JOINTS = slice(3, 11)


@dataclasses.dataclass(frozen=True)
class PhysicsConfig:
    """How the MuJoCo model is stepped."""

    xml_path: str = ""  # robot XML; empty means the packaged xml/planar_quadruped.xml
    physics_dt: float = 0.01  # physics time step (s): the paper's; the authors' code used 0.002
    substeps: int = 1  # physics steps per control step (control period = dt * substeps)
    solver_iterations: int = 4  # Newton solver iterations per physics step
    ls_iterations: int = 8  # line-search trips per solver iteration; all run under vmap (2: faster)
    implicit_damping: bool = False  # torque law damping integrated implicitly (see integrator.py)
    # compile the explicit and the implicit step both, each env taking the one its traced
    # settings name (`env.TaskSettings`): what the study's damping variant needs
    mixed_damping: bool = False
    # MJX's implementation of the step: auto (MJX-Warp on a CUDA GPU where warp-lang imports,
    # MJX-JAX otherwise), jax or warp (physics_backend.py)
    impl: str = "auto"

    @property
    def control_dt(self) -> float:
        """Seconds between two policy actions."""
        return self.physics_dt * self.substeps


def load_model(physics: PhysicsConfig) -> mujoco.MjModel:
    """Read the robot XML and apply the physics options; fails with one clear sentence."""
    path = Path(physics.xml_path) if physics.xml_path else DEFAULT_XML
    if path.is_dir():
        raise ModelError(f"robot XML {os.fspath(path)!r} is a folder, not a file")
    if not path.is_file():
        raise ModelError(f"robot XML not found: {os.fspath(path)!r}")
    try:
        model = mujoco.MjModel.from_xml_path(os.fspath(path))
    except ValueError as err:
        first = str(err).strip().splitlines()[0] if str(err).strip() else "parse error"
        raise ModelError(f"robot XML {os.fspath(path)!r} is invalid: {first}") from None
    if model.nq != 11 or model.nu != NUM_JOINTS or model.nsite != NUM_LEGS:
        raise ModelError(
            f"robot XML {os.fspath(path)!r} is not the planar quadruped "
            f"(needs nq=11, nu=8 and 4 foot sites; got nq={model.nq}, nu={model.nu}, "
            f"nsite={model.nsite})"
        )
    model.opt.timestep = physics.physics_dt
    model.opt.iterations = physics.solver_iterations
    model.opt.ls_iterations = physics.ls_iterations
    return model


def standing_qpos(model: mujoco.MjModel) -> np.ndarray:
    """The 'stand' keyframe: hip -45 deg, knee 90 deg, feet on the floor."""
    return np.array(model.key("stand").qpos)


def standing_data(model: mujoco.MjModel) -> mujoco.MjData:
    """Native MuJoCo data at the 'stand' keyframe, at rest, after a forward pass."""
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("stand").id)
    mujoco.mj_forward(model, data)
    return data


def torso_id(model: mujoco.MjModel) -> int:
    """Body index of the torso (where disturbance forces act by default)."""
    return model.body(TORSO_BODY).id
