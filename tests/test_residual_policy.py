"""The residual policy (`policies.decode_residual`): the trot planner's foot targets and gains plus
a TD3 actor's bounded foot-position corrections. Held here: with zero corrections it is the
highly structured policy, torque for torque; a correction moves a foot target by at most
`task.residual_bound`; its TD3 actor starts at the reference trot with zero corrections; the
registry, the validation, the Gymnasium env and (slow) the command line take it."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from mjx_quad.errors import ConfigError
from mjx_quad.learn.agents import td3
from mjx_quad.learn.algorithms import algorithm_of
from mjx_quad.learn.config import TrainConfig
from mjx_quad.run.validation import validate
from mjx_quad.sim import policies
from mjx_quad.sim.controllers import impedance, planner
from mjx_quad.sim.env import TaskConfig

RNG = np.random.default_rng(0)
Q = RNG.uniform(-1, 1, 8).astype(np.float32)
QD = RNG.uniform(-5, 5, 8).astype(np.float32)
SMALL = td3.TD3Config(actor_hidden=(16,), critic_hidden=(16,), batch_size=8)


def _planner_and_residual(planner_actions: int, residual) -> np.ndarray:
    u = RNG.uniform(-1, 1, planner_actions).astype(np.float32)
    return np.concatenate([u, np.asarray(residual, np.float32)])


@pytest.mark.parametrize("gait", ["trot", "pace", "learned"])
def test_zero_residual_is_the_highly_structured_policy_exactly(gait):
    spec = policies.get_policy("residual", gait)
    highly = policies.get_policy("highly_structured", gait)
    assert spec.action_size == highly.action_size + policies.RESIDUAL_ACTIONS
    assert spec.action_low == -1.0 and spec.actor_input == "observation"
    for v_d, phase in [(1.0, 0.0), (3.0, 0.37), (5.0, 0.81)]:
        action = _planner_and_residual(highly.action_size, np.zeros(8))
        law, period = spec.decode(action, v_d, phase)
        planner_action = 0.5 * (jnp.asarray(action[: highly.action_size]) + 1.0)
        expected, expected_period = highly.decode(planner_action, v_d, phase)
        np.testing.assert_array_equal(law(Q, QD), expected(Q, QD))
        np.testing.assert_array_equal(period, expected_period)


def test_a_correction_moves_a_foot_target_by_at_most_the_bound(monkeypatch):
    positions = []
    real = impedance.target_from_cartesian

    def recorded(p, v):
        positions.append(np.asarray(p))
        return real(p, v)

    monkeypatch.setattr(impedance, "target_from_cartesian", recorded)
    bound = 0.03
    spec = policies.get_policy("residual", residual_bound=bound)
    base = _planner_and_residual(16, np.zeros(8))
    spec.decode(base, 3.0, 0.2)
    for residual in [np.ones(8), -np.ones(8), 5 * np.ones(8), RNG.uniform(-3, 3, 8)]:
        action = base.copy()
        action[16:] = residual
        spec.decode(action, 3.0, 0.2)
        moved = positions[-1] - positions[0]
        assert np.all(np.abs(moved) <= bound + 1e-6)
        np.testing.assert_allclose(moved, bound * np.clip(residual, -1, 1).reshape(4, 2), atol=1e-6)


def test_the_actor_starts_at_the_reference_trot_with_zero_residual():
    initial = policies.POLICIES["residual"].initial_action()
    assert initial.shape == (24,) and np.all(initial[16:] == 0.0)
    agent = td3.init_anchored(jax.random.PRNGKey(0), 26, initial, SMALL)
    obs = jnp.asarray(RNG.normal(size=(5, 26)), jnp.float32)
    action = np.asarray(td3.policy(td3.acting_params(agent), obs))
    assert np.all(action[:, 16:] == 0.0)
    reference = np.asarray(planner.reference_action())
    np.testing.assert_allclose(0.5 * (action[:, :16] + 1.0), np.tile(reference, (5, 1)), atol=0.011)
    np.testing.assert_array_equal(
        agent.target_actor_params["params"]["mlp"]["layer_1"]["bias"],
        agent.actor_params["params"]["mlp"]["layer_1"]["bias"],
    )
    learned = policies.get_policy("residual", "learned").initial_action()
    assert learned.shape == (27,) and np.all(learned[19:] == 0)
    np.testing.assert_allclose(0.5 * (learned[16:19] + 1), planner.GAITS["trot"][1:], atol=0.011)
    assert all(policies.POLICIES[p].initial_action is None for p in ("direct", "structured"))


def test_the_td3_loop_starts_the_residual_actor_anchored():
    from mjx_quad.learn.loops.td3_loop import TD3Loop
    from mjx_quad.sim.env import EnvConfig, QuadrupedEnv

    cfg = validate(TrainConfig(policy="residual", num_envs=2, buffer_size=200, td3=SMALL))
    env = QuadrupedEnv(EnvConfig(policy="residual", task=cfg.task, physics=cfg.physics))
    state = TD3Loop.build(cfg, env).init(jax.random.PRNGKey(1))
    last = state.agent.actor_params["params"]["mlp"]["layer_1"]
    assert np.all(np.asarray(last["kernel"]) == 0.0)
    np.testing.assert_allclose(last["bias"], np.arctanh(env.policy.initial_action()), rtol=1e-6)


def test_the_registry_and_the_validation_take_residual_and_refuse_a_bad_bound():
    assert algorithm_of("residual") == "td3"
    validate(TrainConfig(policy="residual", task=TaskConfig(gait="pace", residual_bound=0.1)))
    with pytest.raises(ConfigError, match=r"^task.residual_bound must be positive \(m\), got 0.0$"):
        validate(TrainConfig(policy="residual", task=TaskConfig(residual_bound=0.0)))
    with pytest.raises(ConfigError, match="pass it with policy=residual"):
        validate(TrainConfig(policy="direct", task=TaskConfig(residual_bound=0.1)))
    with pytest.raises(ValueError, match="the residual bound must be > 0 m"):
        policies.get_policy("residual", residual_bound=-0.01)
    with pytest.raises(ValueError, match="no gait clock"):
        policies.padded_policy(("structured", "residual"))


def test_the_gymnasium_env_runs_the_residual_policy_on_its_clock():
    from mjx_quad.interop.gym_env import PlanarQuadrupedEnv

    env = PlanarQuadrupedEnv(policy="residual")
    obs, _ = env.reset(seed=0, options={"v_d": 3.0})
    start = env.phase
    assert env.action_space.shape == (24,) and env.observation_space.shape == (28,) and start > 0
    obs, reward, *_ = env.step(policies.POLICIES["residual"].initial_action())
    assert np.all(np.isfinite(obs)) and np.isfinite(reward) and env.phase != start
    angle = 2 * np.pi * env.phase
    np.testing.assert_allclose(obs[26:], [np.sin(angle), np.cos(angle)], atol=1e-5)


def test_the_residual_observation_ends_with_the_gait_clock_and_the_others_do_not():
    from mjx_quad.sim.env import EnvConfig, QuadrupedEnv

    env = QuadrupedEnv(EnvConfig(policy="residual"))
    state = jax.jit(env.reset)(jax.random.key(0))
    angle = 2 * np.pi * float(state.gait_phase)
    assert env.observation_size == env.actor_input_size == 28 and state.obs.shape == (28,)
    np.testing.assert_allclose(state.obs[26:], [np.sin(angle), np.cos(angle)], atol=1e-6)
    highly = QuadrupedEnv(EnvConfig(policy="highly_structured"))
    other = jax.jit(highly.reset)(jax.random.key(0))
    np.testing.assert_array_equal(other.obs, state.obs[:26])


def test_the_study_trains_residual_as_its_own_td3_program_with_a_gait():
    from mjx_quad.analysis.study import protocol, table

    args = protocol.parse_args(["--policies", "direct,structured,residual", "--gait", "trot"])
    protocol.check_args(args)
    assert protocol.programs(args) == ["direct+structured", "residual"]
    assert protocol.parse_args([]).policies == "direct,structured,highly_structured"
    cfg = protocol.train_config(protocol.parse_args(["--policies", "residual"]), "residual")
    assert cfg.algorithm == "td3" and cfg.policy == "residual"
    with pytest.raises(SystemExit):
        protocol.check_args(
            protocol.parse_args(["--policies", "direct,residual", "--gait", "pace"])
        )
    protocol.check_args(protocol.parse_args(["--policies", "residual", "--gait", "pace"]))
    assert "residual" not in table.PAPER["highest_reward"]


def test_the_random_phase_walks_the_trot_and_draws_the_corrections():
    spec = policies.get_policy("residual")
    uniform = RNG.uniform(-1, 1, (5, spec.action_size)).astype(np.float32)
    action = np.asarray(spec.random_phase_action(uniform))
    initial = spec.initial_action()
    n = spec.action_size - policies.RESIDUAL_ACTIONS
    np.testing.assert_array_equal(action[:, :n], np.broadcast_to(initial[:n], (5, n)))
    np.testing.assert_array_equal(action[:, n:], uniform[:, n:])
    direct = policies.get_policy("direct")
    np.testing.assert_array_equal(direct.random_phase_action(uniform[:, :8]), uniform[:, :8])
