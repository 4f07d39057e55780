"""The planar quadruped as a Gymnasium environment on native MuJoCo (float64, on the CPU).

    import gymnasium, mjx_quad
    env = gymnasium.make("mjx_quad/PlanarQuadruped-v0", policy="structured")

Importing `mjx_quad` registers the id where `gymnasium` is installed (`pip install
mjx_quad[gym]`). The robot, action spaces, observation, reward, early stop and time limit are
those of the MJX env (`mjx_quad.sim.env`, docs/MODEL.md §6): the same XML and `PhysicsConfig`, and
the same decoders (`mjx_quad.sim.policies`), jitted once and called per control step on the
CPU; only the physics step is MuJoCo's own `mj_step`. No disturbance forces act (the disturbance
test stays in `mjx_quad.analysis.evaluate`). `reset(options={"v_d": 3.0})` fixes the desired
speed; otherwise it is drawn from U(v_min, v_max) with the env's `np_random`.
"""

import gymnasium
import jax
import jax.numpy as jnp
import mujoco
import numpy as np

from mjx_quad.sim import reward, robot
from mjx_quad.sim.controllers import planner
from mjx_quad.sim.env import OBSERVATION_SIZE, EnvConfig, TaskConfig
from mjx_quad.sim.policies import PLANNER_POLICIES, get_policy, structured_box_index

ENV_ID = "mjx_quad/PlanarQuadruped-v0"
DEFAULT_TASK = TaskConfig()
DEFAULT_PHYSICS = robot.PhysicsConfig()


class PlanarQuadrupedEnv(gymnasium.Env):
    """One planar quadruped; `policy` picks the action space (direct, structured,
    highly_structured, residual) and `early_stop` the paper's cost function."""

    metadata = {"render_modes": []}

    def __init__(
        self,
        policy: str = "structured",
        early_stop: bool = True,
        task: TaskConfig = DEFAULT_TASK,
        physics: robot.PhysicsConfig = DEFAULT_PHYSICS,
    ):
        if physics.implicit_damping:
            raise ValueError(
                "the Gymnasium env steps with MuJoCo's own integrator: no implicit damping"
            )
        self.config = EnvConfig(policy=policy, early_stop=early_stop, task=task, physics=physics)
        self.policy_spec = get_policy(policy, task.gait, task.residual_bound)
        self.decode = self.policy_spec.decode
        self.structured_box = structured_box_index(task.structured_box)
        self.model = robot.load_model(physics)
        self.data = robot.standing_data(self.model)
        self._start = robot.standing_data(self.model)
        self.control_dt = physics.control_dt
        self.action_space = gymnasium.spaces.Box(
            self.policy_spec.action_low, 1.0, (self.policy_spec.action_size,), np.float32
        )
        self.observation_space = gymnasium.spaces.Box(
            -np.inf, np.inf, (OBSERVATION_SIZE + 2 * self.policy_spec.observes_phase,), np.float32
        )
        self._torque = jax.jit(self._torque_law)
        self._advance = jax.jit(planner.advance_phase, static_argnums=2)
        self.v_d = 0.0
        self.phase = 0.0
        self.steps = 0
        self.contact = np.zeros(4, bool)

    def _torque_law(self, action, v_d, phase, q, qd):
        """The decoder's torque law at (q, qd), and the gait period (0 without a clock)."""
        law, period = self.decode(action, v_d, phase, self.structured_box)
        return law(q, qd), (jnp.zeros(()) if period is None else period)

    def _contact(self) -> np.ndarray:
        return self.data.site_xpos[:, 2] - robot.FOOT_RADIUS < self.config.task.contact_threshold

    def _observation(self) -> np.ndarray:
        d = self.data
        return np.concatenate(
            [
                [self.v_d],
                d.qpos[robot.ROOT_Z : robot.ROOT_PITCH + 1],
                d.qpos[robot.LEG_JOINTS],
                d.qvel,
                self.contact.astype(np.float64),
                *([self._clock()] if self.policy_spec.observes_phase else []),
            ]
        ).astype(np.float32)

    def _clock(self) -> np.ndarray:
        """(sin 2 pi phi, cos 2 pi phi) of the gait clock, in float32 as the MJX env's."""
        angle = np.float32(2 * np.pi) * np.float32(self.phase)
        return np.array([np.sin(angle), np.cos(angle)], np.float32)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """The standing pose; v_d from `options["v_d"]` or drawn. Returns (obs, info)."""
        super().reset(seed=seed)
        task = self.config.task
        options = options or {}
        if "v_d" in options:
            self.v_d = float(options["v_d"])
        else:
            self.v_d = float(self.np_random.uniform(task.v_min, task.v_max))
        mujoco.mj_copyData(self.data, self.model, self._start)
        self.steps = 0
        self.contact = self._contact()
        self.phase = 0.0
        if self.policy_spec.name in PLANNER_POLICIES:  # a gait clock
            nominal = planner.decode(jnp.full(16, 0.8), jnp.float32(self.v_d))
            self.phase = float(planner.initial_phase(nominal))
        return self._observation(), {"desired_velocity": self.v_d}

    def step(self, action):
        """One control step; returns (obs, reward, terminated, truncated, info)."""
        task, physics = self.config.task, self.config.physics
        action = np.asarray(action, np.float32)
        v_d = np.float32(self.v_d)
        before = (
            self.data.qpos.copy(),
            self.data.qvel.copy(),
            self.data.act.copy(),
            self.data.time,
        )
        power = 0.0
        for substep in range(physics.substeps):
            q, qd = self.data.qpos[robot.LEG_JOINTS], self.data.qvel[robot.LEG_JOINTS]
            if substep == 0 or task.impedance_every_substep:
                tau, period = self._torque(action, v_d, np.float32(self.phase), q, qd)
                tau = np.asarray(tau, np.float64)
            self.data.ctrl[:] = tau
            mujoco.mj_step(self.model, self.data)
            power += float(np.sum(np.abs(tau * self.data.qvel[robot.LEG_JOINTS])))
        d = self.data
        finite = bool(
            np.all(np.isfinite(d.qpos))
            and np.all(np.isfinite(d.qvel))
            and np.all(np.abs(d.qvel) < task.fault_velocity)
        )
        if not finite:  # as the MJX env: keep the last finite state and end the episode
            d.qpos[:], d.qvel[:], d.act[:] = before[0], before[1], before[2]
            d.time = before[3]
            mujoco.mj_forward(self.model, d)
        contact = self._contact()
        if self.policy_spec.name in PLANNER_POLICIES:  # a gait clock
            touchdown = bool(contact[0] and not self.contact[0])
            self.phase = float(
                self._advance(np.float32(self.phase), period, self.control_dt, touchdown)
            )
        self.contact = contact
        self.steps += 1
        forward_velocity = float(d.qvel[robot.ROOT_X])
        mean_power = power / physics.substeps
        terms = reward.terms(forward_velocity, self.v_d, mean_power, task.energy_weight)
        step_reward = reward.total(terms) if finite else 0.0
        pitch, height = d.qpos[robot.ROOT_PITCH], d.qpos[robot.ROOT_Z]
        fallen = bool(reward.fallen(pitch, height, task.max_pitch, task.min_height))
        terminated = (fallen and self.config.early_stop) or not finite
        truncated = self.steps >= task.episode_steps and not terminated
        info = {
            **{f"reward_{name}": float(terms[name]) for name in reward.TERMS},
            "forward_velocity": forward_velocity,
            "desired_velocity": self.v_d,
            "power": mean_power,
            "fallen": fallen,
            "nonfinite": not finite,
        }
        return self._observation(), float(step_reward), terminated, truncated, info
