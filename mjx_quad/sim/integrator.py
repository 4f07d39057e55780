"""One MJX physics step with the joint torque law's velocity feedback integrated implicitly.

The impedance law τ(q, q̇) = Jᵀ(K(r_d − r) + B(ṙ_d − J q̇)) is stiff: with b_r ≈ 263 N·s/m on a
leg of about a kilogram, MuJoCo's explicit treatment of a motor torque needs small steps (or, as
in the authors' model and ours, the legs' armature). MuJoCo integrates its *own* joint damping
implicitly (Euler: (M + h·D) q̈ = f); this step does the same for the law's damping
D = −∂τ/∂q̇, taken from the law by automatic differentiation (so torque clipping, the planner and
any future law are covered), the way MuJoCo's `implicitfast` integrator treats actuator velocity
gains. It is an option (`physics.implicit_damping=true`, with the law at every physics step),
not the default: with the armature, the explicit step trots at the paper's 0.01 s.

Everything else is MJX's own: `mjx.forward` computes the smooth and constraint forces with the
explicit torque; only the velocity update solves the damped system. All joints of the planar robot
are hinges or slides, so positions integrate as q + h q̇ (no quaternions).
"""

from collections.abc import Callable

import jax
import jax.numpy as jnp
from mujoco import mjx

from mjx_quad.sim import robot

TorqueLaw = Callable[[jax.Array, jax.Array], jax.Array]


def step(model: mjx.Model, data: mjx.Data, law: TorqueLaw) -> tuple[mjx.Data, jax.Array]:
    """Advance `data` by one physics step under the leg torques `law(q, q̇)`.

    `data.xfrc_applied` is used as set by the caller. Returns the new data and the leg torque
    the step applied: the law at the start of the step with its damping taken at the new
    velocity, τ − D (q̇' − q̇).
    """
    legs = robot.LEG_JOINTS
    q, qd = data.qpos[legs], data.qvel[legs]
    tau = law(q, qd)
    damping = -jax.jacfwd(lambda v: law(q, v))(qd)  # (8, 8); zero for torques set directly
    data = mjx.forward(model, data.replace(ctrl=tau))

    h = model.opt.timestep
    mass = mjx.full_m(model, data)
    damped = mass.at[legs, legs].add(h * damping) + jnp.diag(h * model.dof_damping)
    qacc = jnp.linalg.solve(damped, data.qfrc_smooth + data.qfrc_constraint)
    qvel = data.qvel + h * qacc
    applied = tau - damping @ (h * qacc[legs])
    return (
        data.replace(
            qvel=qvel,
            qpos=data.qpos + h * qvel,
            time=data.time + h,
            qacc_warmstart=data.qacc,
        ),
        applied,
    )
