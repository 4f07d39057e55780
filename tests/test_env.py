"""The MJX environment: model facts, sizes, vmap, the hand-set trot, end conditions, faults."""

import dataclasses
import json

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
import pytest
from helpers import one_sentence_exit
from mujoco import mjx

from mjx_quad.analysis import hand_set_trot as trot_stability
from mjx_quad.sim import env as env_module
from mjx_quad.sim import physics_backend, robot
from mjx_quad.sim.env import EnvConfig, ForceSchedule, QuadrupedEnv, TaskConfig, VelocitySchedule
from mjx_quad.sim.policies import POLICIES, get_policy
from mjx_quad.sim.rollout import evaluate, replace_done, reset_batch, run_episodes


@pytest.fixture(scope="module")
def model():
    return robot.load_model(robot.PhysicsConfig())


def test_total_mass_and_joint_ranges(model):
    assert abs(float(np.sum(model.body_mass)) - 14.0) < 0.05
    for leg in robot.LEGS:
        np.testing.assert_allclose(np.rad2deg(model.joint(f"hip_{leg}").range), [-80, 80])
        np.testing.assert_allclose(np.rad2deg(model.joint(f"knee_{leg}").range), [10, 170])
    np.testing.assert_allclose(model.actuator_ctrlrange, np.tile([-100.0, 100.0], (8, 1)))
    assert model.opt.timestep == pytest.approx(0.01)  # the paper's step, one per control step


def test_the_authors_armature_and_softness(model):
    """Armature 0.1 on all 8 leg joints (none on the root), soft limits and contacts."""
    names = [f"{kind}_{leg}" for leg in robot.LEGS for kind in ("hip", "knee")]
    legs = [model.joint(name).dofadr[0] for name in names]
    assert sorted(legs) == list(range(3, 11))
    np.testing.assert_allclose(model.dof_armature[legs], 0.1)
    np.testing.assert_allclose(model.dof_armature[:3], 0.0)
    leg_joints = [model.joint(name).id for name in names]
    np.testing.assert_allclose(model.jnt_solimp[leg_joints, :3], np.tile([0, 0.8, 0.03], (8, 1)))
    np.testing.assert_allclose(model.jnt_solref[leg_joints], np.tile([0.02, 1.0], (8, 1)))
    np.testing.assert_allclose(model.pair_solimp[:, :3], np.tile([0, 0.8, 0.01], (5, 1)))
    np.testing.assert_allclose(model.pair_solref, np.tile([0.02, 1.0], (5, 1)))
    np.testing.assert_allclose(model.pair_friction[:, :2], 0.9)


def test_only_explicit_floor_pairs_collide(model):
    """The shanks (feet and knees) and the torso (hips) meet the floor; nothing else collides."""
    assert np.all(model.geom_contype == 0) and np.all(model.geom_conaffinity == 0)
    floor = model.geom("floor").id
    assert model.npair == 5 and np.all(model.pair_geom1 == floor)
    names = {model.geom(int(g)).name for g in model.pair_geom2}
    assert names == {"torso"} | {f"shank_{leg}" for leg in robot.LEGS}


def test_standing_keyframe_puts_the_feet_on_the_floor(model):
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("stand").id)
    mujoco.mj_forward(model, data)
    foot_gap = data.site_xpos[:, 2] - robot.FOOT_RADIUS
    assert np.all(foot_gap >= 0) and np.all(foot_gap < 2e-3)
    np.testing.assert_allclose(data.site_xpos[:, 0], [0.3, 0.3, -0.3, -0.3], atol=1e-6)


@pytest.mark.slow
def test_the_standing_start_steps_as_the_pose_alone(model):
    """The env's start (native MuJoCo's forward pass handed to MJX) has the keyframe's foot
    positions, and a step from it is bit for bit a step from the bare pose: every field the two
    could differ in is computed anew by `mjx.step`."""
    env = QuadrupedEnv(EnvConfig(policy="direct"))
    start = env.reset(jax.random.key(0))
    native = robot.standing_data(env.mj_model)
    np.testing.assert_allclose(start.data.site_xpos, native.site_xpos, atol=1e-6)
    bare = mjx.make_data(env.model).replace(qpos=start.data.qpos)
    step = jax.jit(env.step)
    action = jnp.linspace(-0.5, 0.5, 8)
    a, b = step(start, action), step(start.replace(data=bare), action)
    np.testing.assert_array_equal(a.data.qpos, b.data.qpos)
    np.testing.assert_array_equal(a.data.qvel, b.data.qvel)
    np.testing.assert_array_equal(a.obs, b.obs)


@pytest.mark.parametrize(
    "name, action_size, actor_input",
    [("direct", 8, 26), ("structured", 20, 26), ("highly_structured", 16, 1), ("residual", 24, 28)],
)
def test_observation_and_action_sizes(name, action_size, actor_input):
    env = QuadrupedEnv(EnvConfig(policy=name))
    state = jax.eval_shape(env.reset, jax.random.key(0))
    assert state.obs.shape == (26 + 2 * (name == "residual"),)  # the residual's gait clock
    assert env.action_size == action_size == get_policy(name).action_size
    assert jax.eval_shape(env.actor_input, state.obs).shape == (actor_input,)


def test_unknown_policy_is_one_clear_error():
    with pytest.raises(ValueError, match="unknown policy 'trot'.*direct, structured"):
        get_policy("trot")
    assert set(POLICIES) == {"direct", "structured", "highly_structured", "residual"}


@pytest.mark.slow
def test_hand_set_trot_runs_at_every_speed_at_the_default_physics(capsys, tmp_path):
    """1, 1.5, ..., 5 m/s for 10 s at the paper's single 0.01 s step: finite physics, no fall up
    to 4.5 m/s, mean speed within 25 % of v_d up to 4 m/s. At 5 m/s the one fixed action is at
    its edge: whether it falls within 10 s turns on float rounding (it stands with XLA's default
    CPU codegen and falls after 9.6 s with the suite's fusion emitters off), so there it must
    only run on. Through benchmarks/trot_stability.py, so its numbers are tested too."""
    out = tmp_path / "trot.json"
    trot_stability.main(["--out", str(out)])
    result = json.loads(out.read_text())
    assert result["physics"] == dataclasses.asdict(robot.PhysicsConfig())
    speeds = [r["v_d"] for r in result["speeds"]]
    assert speeds == [1.0 + 0.5 * k for k in range(9)]
    for r in result["speeds"]:
        assert r["nonfinite_steps"] == 0, r
        if r["v_d"] <= 4.5:
            assert r["fallen_steps"] == 0 and r["runs"], r
            assert r["return_per_1000_steps"] >= 500, r
        if r["v_d"] <= 4.0:
            assert abs(r["mean_speed"] - r["v_d"]) <= 0.25 * r["v_d"], r
    every = all(r["runs"] for r in result["speeds"])
    assert result["every_speed_runs"] == every
    assert f"every speed runs: {'yes' if every else 'no'}" in capsys.readouterr().out


@pytest.mark.slow
@pytest.mark.parametrize("ls_iterations", [2])  # the faster solver setting of PERFORMANCE.md
def test_hand_set_trot_runs_at_3_m_s_with_fewer_line_search_iterations(ls_iterations, tmp_path):
    out = tmp_path / "trot.json"
    trot_stability.main(["--speeds", "3", "--ls-iterations", str(ls_iterations), "--out", str(out)])
    result = json.loads(out.read_text())
    (record,) = result["speeds"]
    assert result["physics"]["ls_iterations"] == ls_iterations
    assert record["fallen_steps"] == 0 and record["nonfinite_steps"] == 0 and record["runs"]
    assert 0.75 * 3.0 <= record["mean_speed"] <= 1.25 * 3.0
    assert record["return_per_1000_steps"] >= 600
    # the env that trot_stability steps takes the setting into the model MJX runs
    env = QuadrupedEnv(EnvConfig(physics=robot.PhysicsConfig(ls_iterations=ls_iterations)))
    assert env.mj_model.opt.ls_iterations == int(env.model.opt.ls_iterations) == ls_iterations


def test_trot_stability_bad_flags(capsys, tmp_path):
    bad = one_sentence_exit(capsys, trot_stability.parse_args, ["--speeds", "fast"])
    assert bad.startswith("error: --speeds must be a comma list of numbers")
    empty = one_sentence_exit(capsys, trot_stability.parse_args, ["--speeds", ","])
    assert empty.startswith("error: --speeds must list at least one positive speed")
    missing = ["--xml-path", str(tmp_path / "missing.xml")]
    assert one_sentence_exit(capsys, trot_stability.main, missing).startswith(
        "error: robot XML not found"
    )


@pytest.fixture(scope="module")
def direct_env():
    env = QuadrupedEnv(EnvConfig(policy="direct", task=TaskConfig(episode_steps=300)))
    return env, jax.jit(env.reset), jax.jit(env.step)


def zero_torque(actor_input: jax.Array) -> jax.Array:
    """The direct policy's actor that commands no torque, for a batch of envs."""
    return jnp.zeros((actor_input.shape[0], 8))


@pytest.fixture(scope="module")
def zero_torque_rollout(direct_env):
    """One jitted `run_episodes` of the direct env under zero torques, shared by two tests."""
    env, _, _ = direct_env
    return jax.jit(lambda s: run_episodes(env, s, zero_torque))


@pytest.fixture
def step_traces(monkeypatch) -> list:
    """The action shape of every trace of `QuadrupedEnv._step` from here on, with no jitted step
    left from an earlier test (envs of an equal config share one)."""
    traces = []
    step = QuadrupedEnv._step

    def counted_step(self, state, action):
        traces.append(action.shape)
        return step(self, state, action)

    monkeypatch.setattr(QuadrupedEnv, "_step", counted_step)
    monkeypatch.setattr(env_module, "_SHARED_STEPS", {})
    return traces


def test_a_programs_rollouts_share_one_trace_of_the_env_step(step_traces):
    """A training rollout and an evaluation of the same batch, vmapped over runs as the trainer
    does: the jitted step is traced once (its batched form is cached too), which keeps a Table
    II program's trace time down."""
    env = QuadrupedEnv(EnvConfig(policy="direct", task=TaskConfig(episode_steps=5)))

    def run(key):
        training = run_episodes(env, reset_batch(env, key, 3), zero_torque)[1]
        evaluation = evaluate(env, zero_torque, key, 3)
        return training.episode_return + evaluation.episode_return

    jax.eval_shape(jax.vmap(run), jax.random.split(jax.random.PRNGKey(0), 2))
    assert step_traces == [(8,)]


def test_envs_of_an_equal_config_share_one_jitted_step_and_its_traces(step_traces):
    """A program built anew for the same config (each `make_train`) reuses the step's trace."""
    config = EnvConfig(policy="direct", task=TaskConfig(episode_steps=5))
    first, second = QuadrupedEnv(config), QuadrupedEnv(config)
    other = QuadrupedEnv(dataclasses.replace(config, early_stop=False))
    assert second.step is first.step and other.step is not first.step
    for env in (first, second, other):
        states = reset_batch(env, jax.random.PRNGKey(0), 3)
        jax.eval_shape(jax.vmap(env.step), states, jnp.zeros((3, 8)))
    assert step_traces == [(8,), (8,)]  # once for `config`, once for the other


def test_zero_torques_trigger_early_stop(direct_env):
    env, reset, step = direct_env
    state = reset(jax.random.key(1))
    steps = 0
    while not bool(state.done):
        state = step(state, jnp.zeros(8))
        steps += 1
    assert bool(state.terminated) and not bool(state.truncated) and steps < 300
    assert float(state.metrics["fallen"]) == 1.0


@pytest.mark.slow
def test_early_stop_is_traced_so_both_cost_functions_share_a_batch(direct_env, zero_torque_rollout):
    env, _, _ = direct_env
    reset = jax.vmap(lambda k, e: env.reset(k, early_stop=e))
    starts = reset(jax.random.split(jax.random.key(1), 2), jnp.array([True, False]))
    _, result = zero_torque_rollout(starts)
    assert np.all(np.asarray(result.fallen))
    assert int(result.length[0]) < 300 and int(result.length[1]) == 300


@pytest.mark.slow
def test_an_inactive_batch_member_does_not_hold_the_rollout(direct_env, zero_torque_rollout):
    """A vmapped caller's finished member (active=False) gets empty episodes and unchanged
    states; the active member's episodes are those it gets alone."""
    env, _, _ = direct_env
    reset = jax.vmap(lambda k: env.reset(k, early_stop=True))
    starts = jax.vmap(reset)(jax.random.split(jax.random.key(3), (2, 2)))
    rollout = jax.jit(jax.vmap(lambda s, a: run_episodes(env, s, zero_torque, active=a)))
    states, result = rollout(starts, jnp.array([True, False]))
    alone_states, alone = zero_torque_rollout(jax.tree.map(lambda x: x[0], starts))
    np.testing.assert_array_equal(result.length[0], alone.length)
    np.testing.assert_allclose(result.episode_return[0], alone.episode_return, rtol=1e-6)
    assert np.all(np.asarray(alone.length) > 0)
    assert np.all(np.asarray(result.length[1]) == 0)
    assert float(np.abs(result.episode_return[1]).sum()) == 0.0
    np.testing.assert_array_equal(states.data.qpos[1], starts.data.qpos[1])
    # a batch of another width compiles to other fusions: equal up to float32 rounding
    np.testing.assert_allclose(states.data.qpos[0], alone_states.data.qpos, rtol=1e-5, atol=1e-6)


def test_time_limit_is_a_truncation_not_a_termination(direct_env):
    env, reset, step = direct_env
    state = reset(jax.random.key(0))
    state = step(state.replace(steps=jnp.int32(env.config.task.episode_steps - 1)), jnp.zeros(8))
    assert bool(state.truncated) and not bool(state.terminated)
    assert int(state.steps) == env.config.task.episode_steps


def test_non_finite_physics_is_rolled_back_and_flagged(direct_env):
    env, reset, step = direct_env
    state = reset(jax.random.key(2))
    bad = step(state, jnp.full(8, jnp.nan))
    assert bool(bad.nonfinite) and bool(bad.terminated)
    assert float(bad.metrics["nonfinite"]) == 1.0 and float(bad.reward) == 0.0
    assert np.all(np.isfinite(bad.obs))
    np.testing.assert_array_equal(bad.data.qpos, state.data.qpos)
    # only the state is rolled back (the other fields hold the faulted step's NaNs): the next
    # step is the one the last finite state would take
    assert not np.all(np.isfinite(bad.data.qacc))
    after, expected = step(bad, jnp.zeros(8)), step(state, jnp.zeros(8))
    np.testing.assert_array_equal(after.data.qpos, expected.data.qpos)
    np.testing.assert_array_equal(after.data.qvel, expected.data.qvel)
    np.testing.assert_array_equal(after.obs, expected.obs)


def test_replace_done_takes_the_fresh_episodes_where_done(direct_env):
    env = direct_env[0]
    old = reset_batch(env, jax.random.key(4), 2)
    old = old.replace(steps=old.steps + 7, data=old.data.replace(qpos=old.data.qpos + 0.1))
    fresh = reset_batch(env, jax.random.key(5), 2)
    mixed = replace_done(jnp.array([True, False]), fresh, old)

    def compared(s):  # every field of the env states, of their data the state only
        return [s.replace(data=None), *(getattr(s.data, f) for f in physics_backend.STATE_FIELDS)]

    leaves = [jax.tree.leaves(compared(s)) for s in (mixed, fresh, old)]
    assert len(leaves[0]) > len(physics_backend.STATE_FIELDS)
    for leaf_mixed, leaf_fresh, leaf_old in zip(*leaves, strict=True):
        np.testing.assert_array_equal(leaf_mixed[0], leaf_fresh[0])
        np.testing.assert_array_equal(leaf_mixed[1], leaf_old[1])


@pytest.mark.slow
def test_vmap_over_envs_matches_a_loop_over_single_envs(direct_env):
    env, reset, step = direct_env
    keys = jax.random.split(jax.random.key(3), 4)
    actions = jax.random.uniform(jax.random.key(4), (4, 3, 8), minval=-0.5, maxval=0.5)
    batched = jax.vmap(env.reset)(keys)
    vstep = jax.jit(jax.vmap(env.step))
    for t in range(3):
        batched = vstep(batched, actions[:, t])
    for i in range(4):
        single = reset(keys[i])
        for t in range(3):
            single = step(single, actions[i, t])
        np.testing.assert_allclose(batched.obs[i], single.obs, rtol=1e-4, atol=1e-4)
        assert float(batched.velocity.values[i, 0]) == float(single.velocity.values[0])


def test_desired_speed_is_drawn_in_range_and_schedules_are_piecewise(direct_env):
    env, reset, _ = direct_env
    v = jax.vmap(lambda k: reset(k).velocity.values[0])(jax.random.split(jax.random.key(5), 256))
    assert float(v.min()) >= 1.0 and float(v.max()) <= 5.0 and float(v.std()) > 0.8
    schedule = VelocitySchedule(jnp.array([0.0, 4.0, 8.0]), jnp.array([2.0, 4.0, 3.0]))
    got = [float(schedule.at(jnp.float32(t))) for t in (0.0, 3.99, 4.0, 7.5, 8.0, 20.0)]
    assert got == [2.0, 2.0, 4.0, 4.0, 3.0, 3.0]


def test_force_schedule_acts_on_the_chosen_bodies_only_while_active(model):
    torso = robot.torso_id(model)
    mask = jnp.zeros((2, model.nbody)).at[0, torso].set(1.0).at[1, 2].set(1.0)
    schedule = ForceSchedule(
        start=jnp.array([12.0, 16.0]),
        duration=jnp.array([1.0, 1.0]),
        force=jnp.array([[10.0, 0, 0], [-10.0, 0, 0]]),
        body_mask=mask,
    )
    assert float(jnp.abs(schedule.xfrc_applied(jnp.float32(11.99))).sum()) == 0.0
    push = np.asarray(schedule.xfrc_applied(jnp.float32(12.5)))
    assert push[torso, 0] == 10.0 and np.abs(push).sum() == 10.0
    pull = np.asarray(schedule.xfrc_applied(jnp.float32(16.0)))
    assert pull[2, 0] == -10.0 and np.abs(pull).sum() == 10.0
    assert float(jnp.abs(schedule.xfrc_applied(jnp.float32(17.0))).sum()) == 0.0
