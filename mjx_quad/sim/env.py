"""The planar quadruped task in MJX: reset and step as pure, vmappable functions (docs/MODEL.md §6).

One control step: the policy's decoder turns the action into a torque law, `substeps` MJX physics
steps run with it (disturbance forces applied), then reward, termination and truncation are
computed. A non-finite (or diverged: |qvel| > fault_velocity) physics state is never
propagated: the env keeps its last finite state, ends the episode and raises `nonfinite`.

`QuadrupedEnv` holds only static things (the MJX model and the config); all that changes lives in
`EnvState`, so `jax.vmap(env.step)` runs any batch of envs.
"""

import dataclasses
from collections.abc import Callable

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
from flax import struct
from mujoco import mjx

from mjx_quad.sim import integrator, physics_backend, policies, reward, robot
from mjx_quad.sim.controllers import planner

OBSERVATION_SIZE = 26
V_D_INDEX = 0  # the observation's entry that holds v_d, the desired speed (m/s)
# the middle and half-width of the task's v_d range, [1, 5] m/s: networks that take v_d alone
# (the highly structured policy's) see (v_d - 3) / 2, in [-1, 1]
V_D_CENTER = 3.0
V_D_HALF_RANGE = 2.0
PHYSICS_PRECISION = "highest"  # matmul precision of the env step (jax.default_matmul_precision)


@dataclasses.dataclass(frozen=True)
class TaskConfig:
    """The locomotion task of docs/MODEL.md §6."""

    episode_steps: int = 1000  # control steps per episode (10 s at 0.01 s)
    max_pitch: float = 1.0  # rad: |pitch| beyond this is a fall
    min_height: float = 0.3  # m: torso height below this is a fall
    v_min: float = 1.0  # m/s, desired speeds are drawn from U(v_min, v_max) at each reset
    v_max: float = 5.0  # m/s
    energy_weight: float = 0.0  # reward -= energy_weight * sum |tau * qd| (authors' code: 1e-4)
    # structured: the action box, stable or wide (policies.STRUCTURED_BOXES, docs/MODEL.md §4)
    structured_box: str = "stable"
    impedance_every_substep: bool = False  # torque law at every physics step (False: held, 100 Hz)
    contact_threshold: float = 1e-3  # m: a foot touches when its sphere is this close to the floor
    fault_velocity: float = 1e4  # a |generalized velocity| beyond this is a physics fault, like NaN
    # planner policies: trot | pace | bound | pronk, or learned (3 more actions: the offsets)
    gait: str = "trot"
    residual_bound: float = policies.RESIDUAL_BOUND  # m: the residual policy's foot corrections


@dataclasses.dataclass(frozen=True)
class EnvConfig:
    """One environment: which action space, which cost function, the task and the physics."""

    policy: str = "highly_structured"  # direct | structured | highly_structured | residual
    early_stop: bool = True  # end episodes on a fall (the paper's second cost function)
    task: TaskConfig = TaskConfig()
    physics: robot.PhysicsConfig = robot.PhysicsConfig()


@struct.dataclass
class VelocitySchedule:
    """Piecewise-constant desired speed: values[k] holds from times[k] on (times[0] = 0)."""

    times: jnp.ndarray  # (K,) seconds, ascending
    values: jnp.ndarray  # (K,) m/s

    @classmethod
    def constant(cls, v_d) -> "VelocitySchedule":
        """One desired speed for the whole episode."""
        return cls(times=jnp.zeros(1), values=jnp.reshape(jnp.asarray(v_d, jnp.float32), (1,)))

    def at(self, t: jnp.ndarray) -> jnp.ndarray:
        """The desired speed at time t."""
        k = jnp.clip(jnp.sum(t >= self.times) - 1, 0, self.values.shape[0] - 1)
        return self.values[k]


@struct.dataclass
class ForceSchedule:
    """External forces: force[m] (world frame, N) acts on the bodies in body_mask[m] from
    start[m] until start[m] + duration[m] (seconds)."""

    start: jnp.ndarray  # (M,)
    duration: jnp.ndarray  # (M,)
    force: jnp.ndarray  # (M, 3)
    body_mask: jnp.ndarray  # (M, nbody) float, 1 where the force acts

    @classmethod
    def none(cls, nbody: int) -> "ForceSchedule":
        """No disturbance (one zero force, so training and evaluation share shapes)."""
        return cls(jnp.zeros(1), jnp.zeros(1), jnp.zeros((1, 3)), jnp.zeros((1, nbody)))

    def xfrc_applied(self, t: jnp.ndarray) -> jnp.ndarray:
        """MuJoCo's xfrc_applied (nbody, 6) at time t: the sum of the active forces."""
        active = ((t >= self.start) & (t < self.start + self.duration)).astype(jnp.float32)
        force = jnp.einsum("m,mb,mc->bc", active, self.body_mask, self.force)
        return jnp.concatenate([force, jnp.zeros_like(force)], axis=-1)


@struct.dataclass
class TaskSettings:
    """What envs of one program may differ in, as traced values (one per env under vmap); each
    defaults to its config field (`QuadrupedEnv.default_settings`)."""

    energy_weight: jnp.ndarray  # float32, `TaskConfig.energy_weight`
    structured_box: jnp.ndarray  # int32 index into `policies.STRUCTURED_BOXES`
    implicit_damping: jnp.ndarray  # bool, `PhysicsConfig.implicit_damping` (see `damping_paths`)
    policy_member: jnp.ndarray  # int32: a padded policy's acting member; 0 for the others


@struct.dataclass
class EnvState:
    """Everything that changes during an episode, for one env."""

    data: mjx.Data
    gait_phase: jnp.ndarray  # the trot clock's phase in [0, 1) (planner policies only)
    foot_contact: jnp.ndarray  # (4,) bool
    velocity: VelocitySchedule
    forces: ForceSchedule
    steps: jnp.ndarray  # control steps since reset (int32)
    obs: jnp.ndarray  # (26,), (28,) with the residual policy's clock
    reward: jnp.ndarray
    terminated: jnp.ndarray  # bool: a failure (early stop) or a non-finite physics state
    truncated: jnp.ndarray  # bool: the time limit, never a failure
    nonfinite: jnp.ndarray  # bool: this step's physics produced NaN/inf and was rolled back
    metrics: dict  # named reward terms and diagnostics of the last step
    early_stop: jnp.ndarray  # bool: a fall ends this episode (traced, so cost functions vmap)
    settings: TaskSettings

    @property
    def done(self) -> jnp.ndarray:
        """The episode ended (failure or time limit)."""
        return self.terminated | self.truncated


# config -> the jitted step of the first env built with it (see `QuadrupedEnv.__init__`)
_SHARED_STEPS: dict[EnvConfig, Callable[[EnvState, jnp.ndarray], EnvState]] = {}


class QuadrupedEnv:
    """The planar quadruped with one of the four action spaces; reset/step are pure functions."""

    def __init__(self, config: EnvConfig = EnvConfig()):
        self.config = config
        task = config.task
        self.policy = policies.get_policy(config.policy, task.gait, task.residual_bound)
        self.decode = self.policy.decode
        self.mj_model = robot.load_model(config.physics)
        self.structured_box = policies.structured_box_index(config.task.structured_box)
        if "implicit" in self.damping_paths:
            if not config.task.impedance_every_substep and config.physics.substeps > 1:
                raise ValueError("implicit damping needs the torque law at every physics step")
            if self.mj_model.opt.integrator != mujoco.mjtIntegrator.mjINT_EULER:
                raise ValueError("implicit damping replaces the Euler step: the XML must use Euler")
        impl = physics_backend.resolve_impl(
            config.physics.impl, implicit_damping="implicit" in self.damping_paths
        )
        self.physics = physics_backend.make(self.mj_model, impl)
        self.model = self.physics.model
        self.control_dt = config.physics.control_dt
        self.nbody = self.mj_model.nbody
        self.torso_id = robot.torso_id(self.mj_model)
        self.total_mass = float(np.sum(self.mj_model.body_mass))
        # The standing pose's forward pass by native MuJoCo, handed to MJX: the same pytree as
        # a jitted `mjx.forward` gives, without compiling that forward pass. The
        # fields where the two differ (contacts, factorization, constraint rows) are computed
        # anew by every `mjx.step` before use; tests/test_env.py checks a rollout from each.
        self._initial_data = self.physics.put_data(robot.standing_data(self.mj_model))
        # Jitted, the step is traced once per input shape and its batched form is cached, so a
        # program's training and evaluation rollouts share one trace (a shorter trace + lower).
        # The jitted step is shared by every env of an equal config (they compute the same
        # function), so a program built anew for it, as by each `make_train`, reuses those traces.
        self.step = _SHARED_STEPS.setdefault(config, jax.jit(self._step))

    @property
    def damping_paths(self) -> tuple[str, ...]:
        """The physics steps this env's program contains: the config's (explicit or implicit
        damping of the torque law), or both with `physics.mixed_damping`, each env then taking
        the one its `TaskSettings.implicit_damping` names (twice the physics per step)."""
        if self.config.physics.mixed_damping:
            return ("explicit", "implicit")
        return ("implicit",) if self.config.physics.implicit_damping else ("explicit",)

    def default_settings(self) -> TaskSettings:
        """The per-env settings of the config (what `reset` uses unless given others)."""
        return TaskSettings(
            energy_weight=jnp.asarray(self.config.task.energy_weight, jnp.float32),
            structured_box=jnp.asarray(self.structured_box, jnp.int32),
            implicit_damping=jnp.asarray(self.config.physics.implicit_damping, bool),
            policy_member=jnp.zeros((), jnp.int32),
        )

    @property
    def observation_size(self) -> int:
        """Size of the full observation: 26, and the clock's (sin, cos) for the residual policy."""
        return OBSERVATION_SIZE + 2 * self.policy.observes_phase

    @property
    def action_size(self) -> int:
        """Size of the policy's action."""
        return self.policy.action_size

    @property
    def actor_input_size(self) -> int:
        """What the actor sees: the observation, or v_d alone for the highly structured policy."""
        return self.observation_size if self.policy.actor_input == "observation" else 1

    def actor_input(self, obs: jnp.ndarray) -> jnp.ndarray:
        """The actor's input taken from an observation (v_d is its entry `V_D_INDEX`)."""
        if self.policy.actor_input == "observation":
            return obs
        return obs[..., V_D_INDEX : V_D_INDEX + 1]

    def reset(
        self,
        key: jax.Array,
        velocity: VelocitySchedule | None = None,
        forces: ForceSchedule | None = None,
        early_stop: jnp.ndarray | bool | None = None,
        settings: TaskSettings | None = None,
    ) -> EnvState:
        """A new episode from the standing pose; v_d ~ U(v_min, v_max) unless a schedule is given.

        The start is deterministic; the key only draws v_d. `early_stop` and `settings`
        (defaults: the config's) may be traced, so both cost functions, or runs with other
        settings, can run in one vmapped batch.
        """
        if early_stop is None:
            early_stop = self.config.early_stop
        if settings is None:
            settings = self.default_settings()
        if velocity is None:
            v_d = jax.random.uniform(
                key, (), minval=self.config.task.v_min, maxval=self.config.task.v_max
            )
            velocity = VelocitySchedule.constant(v_d)
        if forces is None:
            forces = ForceSchedule.none(self.nbody)
        data = self._initial_data
        v0 = velocity.at(jnp.zeros(()))
        phase = self._initial_phase(v0)
        contact = self._foot_contact(data)
        return EnvState(
            data=data,
            gait_phase=phase,
            foot_contact=contact,
            velocity=velocity,
            forces=forces,
            steps=jnp.zeros((), jnp.int32),
            obs=self._observation(data, v0, contact, phase),
            reward=jnp.zeros(()),
            terminated=jnp.zeros((), bool),
            truncated=jnp.zeros((), bool),
            nonfinite=jnp.zeros((), bool),
            metrics=self._zero_metrics(),
            early_stop=jnp.asarray(early_stop, bool),
            settings=settings,
        )

    def _step(self, state: EnvState, action: jnp.ndarray) -> EnvState:
        """One control step: decode, simulate `substeps` physics steps, reward, end conditions.

        Its matrix products run in true float32 whatever the caller's default: on a GPU, TF32
        tensor cores would cost the physics its accuracy (the networks may use them).
        """
        with jax.default_matmul_precision(PHYSICS_PRECISION):
            return self._step_in_float32(state, action)

    def _step_in_float32(self, state: EnvState, action: jnp.ndarray) -> EnvState:
        task = self.config.task
        t0 = state.steps * self.control_dt
        v_d = state.velocity.at(t0)
        settings = state.settings
        law, period = self.decode(
            action, v_d, state.gait_phase, settings.structured_box, settings.policy_member
        )
        data, power, positive_power, finite = self._physics_steps(state, law, t0)

        contact = self._foot_contact(data)
        phase = state.gait_phase
        if period is not None:
            touchdown = contact[0] & ~state.foot_contact[0]
            phase = planner.advance_phase(phase, period, self.control_dt, touchdown)

        steps = state.steps + 1
        v_next = state.velocity.at(steps * self.control_dt)
        forward_velocity = data.qvel[robot.ROOT_X]
        mean_power = jnp.mean(power)
        terms = reward.terms(forward_velocity, v_d, mean_power, settings.energy_weight)
        step_reward = jnp.where(finite, reward.total(terms), 0.0)

        pitch, height = data.qpos[robot.ROOT_PITCH], data.qpos[robot.ROOT_Z]
        fallen = reward.fallen(pitch, height, task.max_pitch, task.min_height)
        terminated = (fallen & state.early_stop) | ~finite
        truncated = (steps >= task.episode_steps) & ~terminated
        metrics = {
            **{f"reward_{name}": terms[name] for name in reward.TERMS},
            "forward_velocity": forward_velocity,
            "desired_velocity": v_d,
            "power": mean_power,
            "positive_power": jnp.mean(positive_power),
            "fallen": fallen.astype(jnp.float32),
            "nonfinite": (~finite).astype(jnp.float32),
        }
        return state.replace(
            data=data,
            gait_phase=phase,
            foot_contact=contact,
            steps=steps,
            obs=self._observation(data, v_next, contact, phase),
            reward=step_reward,
            terminated=terminated,
            truncated=truncated,
            nonfinite=~finite,
            metrics=metrics,
        )

    def _physics_steps(self, state: EnvState, law, t0: jnp.ndarray):
        """The control step's physics steps under the torque law `law` (the disturbance forces
        of each acting), the state rolled back where they went non-finite (`select_state`):
        (data, summed |power| and positive power per physics step, finite)."""
        task, physics, settings = self.config.task, self.config.physics, state.settings
        if not task.impedance_every_substep:
            held_torque = law(state.data.qpos[robot.LEG_JOINTS], state.data.qvel[robot.LEG_JOINTS])

        def explicit_step(data):
            q, qd = data.qpos[robot.LEG_JOINTS], data.qvel[robot.LEG_JOINTS]
            tau = law(q, qd) if task.impedance_every_substep else held_torque
            return self.physics.step(data.replace(ctrl=tau)), tau

        paths = {
            "explicit": explicit_step,
            "implicit": lambda data: integrator.step(self.model, data, law),
        }

        def physics_step(data, i):
            xfrc = state.forces.xfrc_applied(t0 + i * physics.physics_dt)
            data = data.replace(xfrc_applied=xfrc)
            stepped = [paths[name](data) for name in self.damping_paths]
            if len(stepped) == 2:
                # a batched choice computes both anyway: a select says so plainly
                stepped = [
                    jax.tree.map(lambda e, i: jnp.where(settings.implicit_damping, i, e), *stepped)
                ]
            data, tau = stepped[0]
            power = tau * data.qvel[robot.LEG_JOINTS]
            return data, (jnp.sum(jnp.abs(power)), jnp.sum(jnp.maximum(power, 0.0)))

        data, (power, positive_power) = jax.lax.scan(
            physics_step, state.data, jnp.arange(physics.substeps)
        )
        # A diverged solver can blow up to huge but finite numbers (seen at 1-2 Newton iterations)
        finite = (
            jnp.all(jnp.isfinite(data.qpos))
            & jnp.all(jnp.isfinite(data.qvel))
            & jnp.all(jnp.abs(data.qvel) < task.fault_velocity)
        )
        data = physics_backend.select_state(~finite, state.data, data)
        return data, power, positive_power, finite

    def _initial_phase(self, v_d: jnp.ndarray) -> jnp.ndarray:
        if self.policy.name not in policies.PLANNER_POLICIES:
            return jnp.zeros(())
        # The clock's start needs the gait timing: nominal parameters put FL/BR near mid-stance
        nominal = planner.decode(jnp.full(16, 0.8), v_d)
        return planner.initial_phase(nominal)

    def _foot_contact(self, data: mjx.Data) -> jnp.ndarray:
        foot_height = data.site_xpos[:, 2] - robot.FOOT_RADIUS
        return foot_height < self.config.task.contact_threshold

    def _observation(self, data: mjx.Data, v_d, contact, phase) -> jnp.ndarray:
        angle = 2 * jnp.pi * phase  # the residual policy's gait clock ends its observation
        clock = [jnp.stack([jnp.sin(angle), jnp.cos(angle)])] if self.policy.observes_phase else []
        return jnp.concatenate(
            [
                jnp.reshape(v_d, (1,)),  # at V_D_INDEX
                data.qpos[robot.ROOT_Z : robot.ROOT_PITCH + 1],
                data.qpos[robot.LEG_JOINTS],
                data.qvel,
                contact.astype(jnp.float32),
                *clock,
            ]
        )

    def _zero_metrics(self) -> dict:
        names = (
            *(f"reward_{name}" for name in reward.TERMS),
            "forward_velocity",
            "desired_velocity",
            "power",
            "positive_power",
            "fallen",
            "nonfinite",
        )
        return {name: jnp.zeros(()) for name in names}
