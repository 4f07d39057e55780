"""The disturbance test and gait evaluation: exact forces, hand-checked metrics, a known trot."""

import dataclasses
import json

import jax.numpy as jnp
import numpy as np
import pytest
from helpers import hand_set_actor

from mjx_quad.analysis import evaluate, rollout_plots
from mjx_quad.learn.algorithms import bandit_policy
from mjx_quad.run import curve_plots
from mjx_quad.sim.env import EnvConfig, QuadrupedEnv, VelocitySchedule

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def env():
    return QuadrupedEnv(EnvConfig(policy="highly_structured", early_stop=False))


def test_segments_split_at_every_speed_and_force_change():
    segments = evaluate.DisturbanceConfig().segments()
    starts = [a for a, _ in segments]
    assert starts == [0.0, 4.0, 8.0, 12.0, 13.0, 16.0, 17.0]
    assert segments[-1] == (17.0, 20.0)


@pytest.mark.parametrize("bodies", ["torso", "all"])
def test_force_schedule_acts_on_the_configured_bodies_at_the_configured_times(env, bodies):
    config = evaluate.DisturbanceConfig(bodies=bodies, force_values=(7.0, -3.0))
    forces = evaluate.force_schedule(env, config)
    expected_bodies = [env.torso_id] if bodies == "torso" else list(range(1, env.nbody))
    for t, fx in [(11.99, 0.0), (12.0, 7.0), (12.99, 7.0), (13.0, 0.0), (16.5, -3.0), (17.0, 0)]:
        xfrc = np.asarray(forces.xfrc_applied(jnp.float32(t)))
        assert xfrc.shape == (env.nbody, 6)
        np.testing.assert_allclose(xfrc[expected_bodies, 0], fx, atol=1e-6)
        others = np.delete(xfrc, expected_bodies, axis=0)
        assert np.all(others == 0.0) and np.all(xfrc[:, 1:] == 0.0)


def synthetic_runs() -> dict:
    t = np.arange(1, 2001) * 0.01
    v_d = np.where(t <= 4, 2.0, np.where(t <= 8, 4.0, 3.0))
    run = {
        "time": t,
        "desired_velocity": v_d,
        "forward_velocity": v_d - 0.5,  # |v - v_d| = 0.5 everywhere
        "pitch": 0.1 * np.sin(t),
        "height": 0.4 + 0.02 * np.cos(3 * t),
        "power": np.full_like(t, 100.0),
        "positive_power": np.full_like(t, 60.0),
        "fallen": np.zeros_like(t),
    }
    phase = 2 * np.pi * t / 0.4
    gait = {
        "time": t[:1000],
        "joints": np.stack([np.sin(phase[:1000]), np.cos(phase[:1000])] * 4, axis=-1),
        "fallen": np.zeros(1000),
    }
    stack = lambda d: {k: np.stack([v, v]) for k, v in d.items()}  # noqa: E731
    return {"disturbance": stack(run), "gait": stack(gait), "mass": 14.0}


def test_summary_metrics_against_hand_computed_values():
    runs = synthetic_runs()
    summary = evaluate.summarize(runs)
    d = runs["disturbance"]
    assert summary["std_pitch"]["mean"] == pytest.approx(np.std(d["pitch"][0]))
    assert summary["std_height"]["mean"] == pytest.approx(np.std(d["height"][0]))
    mean_speed = np.mean(d["forward_velocity"][0])
    assert summary["cot"]["mean"] == pytest.approx(100.0 / (14.0 * 9.81 * mean_speed))
    assert summary["cot_positive_work"]["mean"] == pytest.approx(60.0 / (14.0 * 9.81 * mean_speed))
    np.testing.assert_allclose(summary["velocity_error_mean"], 0.5)
    assert summary["falls"] == 0 and summary["std_pitch"]["std"] == pytest.approx(0.0)
    assert summary["periodicity"]["mean"] == pytest.approx(0.0, abs=0.02)  # a perfect circle


@pytest.mark.slow
def test_hand_set_trot_passes_the_disturbance_test_and_is_periodic(tmp_path):
    """The paper's test at the default physics: 2 -> 4 -> 3 m/s, +10 N at 12 s, -10 N at 16 s,
    held 1 s each, on the torso (and, as the authors' code did, on every body): no fall."""
    config = evaluate.DisturbanceConfig()
    every_body = evaluate.DisturbanceConfig(bodies="all")
    env_config = EnvConfig(policy="highly_structured")
    runs, runs_every_body = evaluate.run_test_variants(
        env_config, bandit_policy, hand_set_actor(2), [config, every_body]
    )
    d = runs["disturbance"]
    assert d["forward_velocity"].shape == (2, 2000)
    # MuJoCo got exactly +10 N on the torso during (12, 13] s, -10 N during (16, 17], nothing else
    t = d["time"]
    push = np.where((t > 12.0) & (t <= 13.0 + 1e-6), 10.0, 0.0)
    push += np.where((t > 16.0) & (t <= 17.0 + 1e-6), -10.0, 0.0)
    torso = QuadrupedEnv(env_config).torso_id
    np.testing.assert_allclose(d["force_x"][:, :, torso], push, atol=1e-6)
    assert np.all(np.delete(d["force_x"], torso, axis=2) == 0.0)
    summary = evaluate.summarize(runs, config)
    assert summary["falls"] == 0
    assert evaluate.summarize(runs_every_body, every_body)["falls"] == 0
    assert summary["std_pitch"]["mean"] < 0.2
    assert 0.0 < summary["cot"]["mean"] < 10.0
    assert summary["periodicity"]["mean"] < 0.3  # a trot returns to the same orbit each stride
    # the same actor on both seeds: identical runs
    np.testing.assert_allclose(d["pitch"][0], d["pitch"][1])
    for fn, arg in [
        (rollout_plots.disturbance_tracking, runs["disturbance"]),
        (rollout_plots.joint_orbits, runs["gait"]),
    ]:
        path = fn({"highly_structured": arg}, config, tmp_path / f"{fn.__name__}.png")
        assert path.read_bytes()[:8] == PNG_MAGIC


def test_periodicity_separates_a_trot_from_noise():
    runs = synthetic_runs()
    noisy = dataclasses.replace(evaluate.DisturbanceConfig())
    rng = np.random.default_rng(0)
    runs["gait"]["joints"] = rng.normal(size=runs["gait"]["joints"].shape)
    score = evaluate.summarize(runs, noisy)["periodicity"]["mean"]
    assert score is None or score > 0.5


def test_learning_curve_panels_write_a_png(tmp_path):
    steps = np.arange(1, 5) * 5000
    curves = {"direct": (steps, np.random.default_rng(0).normal(size=(3, 4)))}
    path = curve_plots.learning_curve_panels({"a": curves, "b": curves}, tmp_path / "fig3.png")
    assert path.read_bytes()[:8] == PNG_MAGIC
    assert VelocitySchedule.constant(2.0).values.shape == (1,)


def test_command_line_writes_the_evaluation_and_reports_a_run_that_does_not_advance(
    cli_runs, monkeypatch, capsys
):
    """`python -m mjx_quad.analysis.evaluate RUN_DIR` on a run folder (rollouts replaced by
    synthetic ones, so nothing compiles): JSON and both PNGs written, an infinite COT shown as
    n/a."""
    runs = synthetic_runs()
    runs["disturbance"]["forward_velocity"][1] = -0.1  # seed 1 walks backwards: COT = inf
    monkeypatch.setattr(
        evaluate, "evaluate_run", lambda run_dir, cfg: (runs, evaluate.summarize(runs, cfg))
    )
    run_dir = cli_runs["highly_structured"]
    assert evaluate.main([str(run_dir)]) == 0
    summary = json.loads((run_dir / "evaluation.json").read_text())
    assert summary["cot"]["mean"] is None and summary["per_seed"][0]["cot"] > 0
    assert "COT n/a" in capsys.readouterr().out
    for name in ("disturbance.png", "orbits.png"):
        assert (run_dir / name).read_bytes()[:8] == PNG_MAGIC
    assert evaluate.main([str(run_dir.parent / "missing")]) == 2
