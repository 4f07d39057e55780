"""benchmarks/brax_baselines.py: brax's PPO and SAC scheduled, run and scored with our return."""

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from mjx_quad import upstream_workarounds
from mjx_quad.interop import brax_baseline as bb
from mjx_quad.interop import brax_training
from mjx_quad.run import curves
from mjx_quad.sim.env import EnvConfig, QuadrupedEnv, TaskConfig

EPISODE_STEPS = 20
TINY_PPO = {
    "num_envs": 8,
    "batch_size": 8,
    "unroll_length": 5,
    "num_minibatches": 2,
    "num_updates_per_batch": 1,
    "policy_hidden_layer_sizes": (8,),
    "value_hidden_layer_sizes": (8,),
    "run_evals": False,  # brax's evaluator would compile the env step once more
}
TINY_SAC = {
    "num_envs": 4,
    "grad_updates_per_step": 4,
    "batch_size": 8,
    "hidden_layer_sizes": (8,),
    "min_replay_size": 40,
    "max_replay_size": 1000,
    "num_eval_envs": 1,
}


@pytest.mark.parametrize("total", [300_000, 299_999, 5_000_000, 10_000])
def test_schedule_covers_the_budget_with_at_most_the_points_asked(total):
    for hp in (bb.hyperparameters("ppo", total), bb.SAC_TD3_LIKE):
        if "unroll_length" in hp:
            round_steps, head = hp["batch_size"] * hp["unroll_length"] * hp["num_minibatches"], 0
        else:
            round_steps, head = hp["num_envs"], hp["min_replay_size"]
        points, per_point, steps = brax_training.schedule(total, round_steps, 30, head)
        assert 1 <= points <= 30 and steps == head + points * per_point * round_steps
        assert total <= steps < total + per_point * round_steps or points * per_point == 1


def test_ppo_at_3e5_makes_several_points_and_brax_budgets_take_brax_settings():
    hp = bb.hyperparameters("ppo", 300_000)
    points, _, steps = brax_training.schedule(300_000, 32 * 5 * 32, 30)
    assert hp["num_envs"] == 128 and points == 30 and steps == 307_200
    assert bb.hyperparameters("ppo", 50_000_000)["num_envs"] == 4096
    hp = bb.hyperparameters("ppo", 300_000, ["ppo.num_envs=64", "sac.batch_size=7", "ppo.x=(1,2)"])
    assert hp["num_envs"] == 64 and hp["x"] == (1, 2) and "batch_size" in hp
    assert bb.hyperparameters("sac", 300_000, ["sac.batch_size=7"])["batch_size"] == 7


def test_summary_is_table_two_of_the_seed_mean_curve():
    runs = [
        {
            "algorithm": "ppo",
            "policy": "direct",
            "eval_steps": [10, 20, 30],
            "eval_returns": returns,
            "train_walltime": [5.0, 6.0, 7.0],
            "wall_s": 9.0,
            "train_s": 7.0,
            "compile_s": 4.0,
        }
        for returns in ([100.0, 800.0, 650.0], [100.0, 500.0, 900.0])
    ]
    row = bb.summarize(runs)
    # seed mean: 100, 650, 775: first >= 700 at step 30; highest 775
    assert row["rise_step"] == 30 and row["highest_reward"] == pytest.approx(775.0)
    assert row["rise_steps_per_seed"] == [20, 30] and row["rise_time_s"] == pytest.approx(3.0)
    assert "| ppo | direct | 30 | 30 | 775.0 | 9.0 (4.0, 7.0) | cpu |" in bb.table([row], "cpu")


def test_bad_flags_exit_2():
    for argv in (["--algorithms", "a2c"], ["--policies", "legs"], ["--set", "td3.lr=1"]):
        with pytest.raises(SystemExit) as err:
            bb.check_args(bb.parser().parse_args(argv))
        assert err.value.code == 2


def reference_return(policy: str, make_policy, params, key) -> np.ndarray:
    """Our evaluation return written out step by step: `EVAL_EPISODES` fresh episodes of
    EPISODE_STEPS steps with early stop, the deterministic policy, rewards summed until each
    episode's own end (the study's definition)."""
    env = QuadrupedEnv(
        EnvConfig(policy=policy, early_stop=True, task=TaskConfig(episode_steps=EPISODE_STEPS))
    )
    act = jax.jit(make_policy(params, deterministic=True))  # jitted: not compiled op by op
    states = jax.jit(jax.vmap(env.reset))(jax.random.split(key, brax_training.EVAL_EPISODES))
    step = jax.jit(jax.vmap(env.step))
    total, alive = np.zeros(brax_training.EVAL_EPISODES), np.ones(brax_training.EVAL_EPISODES, bool)
    for _ in range(EPISODE_STEPS):
        states = step(states, act(env.actor_input(states.obs), key)[0])
        total += np.where(alive, np.asarray(states.reward), 0.0)
        alive &= ~np.asarray(states.done)
    return total


@pytest.fixture(scope="module")
def tiny_runs() -> dict:
    """One tiny real run each, both on the structured policy (the second run's env programs
    then come from the compilation cache), with brax replicating its state through
    `upstream_workarounds.device_put_replicated`, as on the GPU image's jax 0.11."""
    ppo_hp = bb.hyperparameters("ppo", 400) | TINY_PPO
    sac_hp = bb.hyperparameters("sac", 200) | TINY_SAC
    with pytest.MonkeyPatch.context() as patch:
        ours = upstream_workarounds.device_put_replicated
        patch.setattr(jax, "device_put_replicated", ours, raising=False)
        return {
            "ppo": brax_training.run_one(
                "ppo", "structured", 400, 0, ppo_hp, EPISODE_STEPS, True, 3, True
            ),
            "sac": brax_training.run_one(
                "sac", "structured", 200, 0, sac_hp, EPISODE_STEPS, True, 3, True
            ),
        }


@pytest.mark.slow
@pytest.mark.parametrize("algorithm", ["ppo", "sac"])
def test_tiny_runs_give_finite_curves_on_brax_schedule(tiny_runs, algorithm):
    run = tiny_runs[algorithm]
    steps, returns = run["eval_steps"], run["eval_returns"]
    assert len(steps) == 3 and steps == sorted(steps) and steps[0] > 0
    expected_last = 480 if algorithm == "ppo" else 40 + 3 * math.ceil(160 / 4 / 3) * 4
    assert steps[-1] == expected_last
    assert np.all(np.isfinite(returns)) and np.all(np.array(returns) <= EPISODE_STEPS)
    assert np.array(run["eval_episode_returns"]).shape == (3, brax_training.EVAL_EPISODES)
    assert len(run["epoch_s"]) == 3 and run["wall_s"] > run["train_s"] > 0
    assert 0 <= run["compile_s"] < run["train_s"] and run["our_eval_s"] > 0
    row = bb.summarize([run])
    assert row["steps"] == steps[-1] and row["highest_reward"] == pytest.approx(max(returns))
    assert row["rise_step"] == curves.rise_step(np.array(steps), np.array(returns))
    if algorithm == "sac":  # brax's own evaluation always runs for SAC
        assert all(np.isfinite(r) for r in run["brax_eval_returns"])


@pytest.mark.slow
@pytest.mark.parametrize("algorithm", ["ppo", "sac"])
def test_the_curve_is_our_return_of_the_policy_brax_had(tiny_runs, algorithm):
    run = tiny_runs[algorithm]
    step, make_policy, params, key = run["last_point"]
    assert step == run["eval_steps"][-1]
    want = reference_return(run["policy"], make_policy, params, key)
    # float32 rounding differs between a batch in a while loop and steps one by one (the
    # impedance law's sums fuse differently); a stochastic policy or a wrong length differs by
    # orders more
    np.testing.assert_allclose(run["eval_episode_returns"][-1], want, rtol=1e-3, atol=1e-3)
    assert run["eval_returns"][-1] == pytest.approx(want.mean(), rel=1e-3, abs=1e-3)
    # the last point's params (SAC: read back from brax's checkpoint) are brax's final params
    for mine, brax in zip(
        jax.tree.leaves(params), jax.tree.leaves(tuple(run["final_params"])), strict=True
    ):
        np.testing.assert_array_equal(np.asarray(mine), np.asarray(jnp.asarray(brax)))
