"""benchmarks/sb3_td3.py: the SB3 hyperparameters come from our TD3 config, the flags and the
missing-SB3 message, the curve summaries; with SB3 installed, a tiny real run."""

import dataclasses
import sys
import tempfile

import numpy as np
import pytest
from helpers import one_sentence_exit

from mjx_quad.interop import sb3_runs
from mjx_quad.learn.agents.td3 import TD3Config


@pytest.fixture(scope="module")
def sb3_td3():
    from mjx_quad.interop import sb3_baseline as sb3_td3

    return sb3_td3


def config(sb3_td3, policy: str = "structured", *flags: str):
    """Ours' training config of `policy` as the benchmark builds it."""
    return sb3_td3.train_config(sb3_td3.parse_args(["--policies", policy, *flags]), policy)


def test_every_sb3_argument_is_our_td3_setting(sb3_td3):
    cfg = config(sb3_td3)
    c = cfg.td3
    assert cfg.num_envs == 1 and cfg.early_stop and cfg.eval_every == 10_000
    assert sb3_runs.sb3_arguments(cfg) == {
        "learning_rate": c.learning_rate,
        "buffer_size": cfg.buffer_size,
        "learning_starts": cfg.random_steps,
        "batch_size": c.batch_size,
        "tau": c.tau,
        "gamma": c.discount,
        "train_freq": [1, "step"],
        "gradient_steps": 1,
        "policy_delay": c.policy_delay,
        "target_policy_noise": c.policy_noise,
        "target_noise_clip": c.noise_clip,
        "action_noise_sigma": c.exploration_noise,
        "policy_kwargs": {
            "net_arch": {"pi": list(c.actor_hidden), "qf": list(c.critic_hidden)},
            "n_critics": c.num_critics,
        },
    }
    # the paper's Table III, as our config holds it
    assert (c.learning_rate, c.batch_size, c.tau, c.discount) == (1e-3, 100, 0.005, 0.99)
    assert (c.policy_noise, c.noise_clip, c.policy_delay, c.exploration_noise) == (
        0.2,
        0.5,
        2,
        0.1,
    )


def test_a_changed_setting_reaches_sb3_and_normalization_is_refused(sb3_td3):
    cfg = config(sb3_td3, "direct", "--cost-function", "no_early_stop")
    assert not cfg.early_stop and cfg.policy == "direct"
    raw = TD3Config(learning_rate=3e-4, actor_hidden=(64,), normalize_observations=False)
    changed = dataclasses.replace(cfg, td3=raw)
    hp = sb3_runs.sb3_arguments(changed)
    assert hp["learning_rate"] == 3e-4 and hp["policy_kwargs"]["net_arch"]["pi"] == [64]
    normalized = dataclasses.replace(cfg, td3=TD3Config(normalize_observations=True))
    with pytest.raises(ValueError, match="normalization"):
        sb3_runs.sb3_arguments(normalized)


def test_missing_sb3_says_how_to_install_it(sb3_td3, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "stable_baselines3", None)  # import fails
    err = one_sentence_exit(capsys, sb3_td3.main, ["--skip-ours", "--total-steps", "1e4"])
    assert 'pip install -e ".[baselines]"' in err and "torch==2.13.0" in err


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--policies", "highly_structured"], "unknown TD3 policy"),
        (["--total-steps", "5e3", "--eval-every", "1e4"], "--eval-every"),
        (["--seeds", "0"], "--seeds"),
        (["--skip-ours", "--skip-sb3"], "nothing to train"),
    ],
)
def test_bad_flags_end_in_one_sentence(sb3_td3, capsys, argv, message):
    assert message in one_sentence_exit(capsys, sb3_td3.main, argv)


def test_summaries_and_timings(sb3_td3):
    cfg = dataclasses.replace(config(sb3_td3), total_steps=40_000)
    record = {
        "eval_steps": [10_000, 20_000, 30_000, 40_000],
        "eval_returns": [[100.0, 650.0, 720.0, 710.0], [100.0, 760.0, 690.0, 800.0]],
    }
    summary = sb3_td3.summarize(record)
    assert summary["rise_step"] == 20_000  # seed mean 705 at the second point
    assert summary["highest_reward"] == pytest.approx(755.0)
    assert summary["rise_step_per_seed"] == [30_000, 20_000]
    assert summary["share_not_reached"] == 0.0
    timed = sb3_td3.timings([1.0, 11.0, 21.0, 31.0], cfg)  # random phase: the first chunk
    assert timed["s_per_1e5"] == pytest.approx(31.0 * 100_000 / 40_000)
    assert timed["learning_s_per_1e5"] == pytest.approx(30.0 * 100_000 / 30_000)
    rng = np.random.default_rng(0)
    v = sb3_runs.eval_velocities(rng, cfg)
    assert v.shape == (cfg.eval_episodes,)
    assert np.all((cfg.task.v_min <= v) & (v <= cfg.task.v_max))


def test_a_tiny_sb3_run_learns_and_is_evaluated(sb3_td3, tmp_path, monkeypatch):
    sb3 = pytest.importorskip("stable_baselines3")
    import torch

    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))  # where SB3's default logger writes

    torch.set_num_threads(1)
    cfg = config(sb3_td3, "structured", "--total-steps", "200", "--eval-every", "100")
    task = dataclasses.replace(cfg.task, episode_steps=20)
    cfg = dataclasses.replace(cfg, random_steps=100, eval_episodes=2, task=task)
    hp = sb3_runs.sb3_arguments(cfg)
    env = _env(cfg)
    model = sb3_runs.make_sb3_model(sb3, env, hp, seed=0)
    assert (model.learning_rate, model.batch_size) == (1e-3, 100)
    assert (model.tau, model.gamma) == (0.005, 0.99)
    assert (model.policy_delay, model.target_policy_noise, model.target_noise_clip) == (2, 0.2, 0.5)
    assert model.learning_starts == 100 and model.buffer_size == cfg.buffer_size
    assert np.allclose(model.action_noise._sigma, 0.1)
    sizes = [m.out_features for m in model.actor.mu if isinstance(m, torch.nn.Linear)]
    assert sizes == [400, 300, env.action_space.shape[0]]
    assert len(model.critic.q_networks) == 2

    run = sb3_runs.run_sb3(sb3, cfg, hp, seed=0)
    assert list(tmp_path.glob("SB3-*")) == []  # no log folder per learn() call
    assert run["eval_steps"] == [100, 200]
    assert np.all(np.isfinite(run["eval_returns"]))
    assert run["updates"] == 200 - 100  # an update after every step past learning_starts
    assert [len(v) for v in run["eval_velocities"]] == [2, 2]
    record = {"policy": "structured", "framework": "sb3", **run, "compile_s": None}
    record |= sb3_td3.timings(run["chunk_end_s"], cfg) | sb3_td3.summarize(
        {**run, "eval_returns": [run["eval_returns"]]}
    )
    line = sb3_td3.table({"records": [record]}).splitlines()[-1]
    assert line.startswith("| structured | sb3 | 200 | — |")


def _env(cfg):
    import gymnasium

    from mjx_quad.interop.gym_env import ENV_ID

    return gymnasium.make(ENV_ID, policy=cfg.policy, task=cfg.task, physics=cfg.physics)
