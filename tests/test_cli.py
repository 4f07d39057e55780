"""The command line end to end: every policy writes a full run folder; bad input exits 2."""

import json
import os
import subprocess
import sys

import jax.numpy as jnp
import numpy as np
import pytest
from command_line_runs import POLICIES, tiny_run
from helpers import unusable_cache_folder

from mjx_quad.errors import ConfigError
from mjx_quad.run import run_folder
from mjx_quad.run.cli_config import FIELDS, field_help, parse_overrides
from mjx_quad.run.run_folder import load_policy, read_config
from mjx_quad.sim.policies import get_policy
from mjx_quad.train import main

RUN_FILES = [
    "config.yaml",
    "curves.json",
    "curves.csv",
    "summary.json",
    "learning_curve.png",
    "best_policy",
    "tb",
]


@pytest.mark.parametrize("policy", POLICIES)
def test_a_cli_run_writes_every_file(cli_runs, policy):
    run_dir = cli_runs[policy]
    for name in RUN_FILES:
        assert (run_dir / name).exists(), name
    assert list((run_dir / "tb").glob("events.out.tfevents.*"))
    assert (run_dir / "learning_curve.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    curves = json.loads((run_dir / "curves.json").read_text())
    assert curves["grid_steps"] == [40, 80, 120, 160, 200, 240] and len(curves["eval_returns"]) == 2
    summary = json.loads((run_dir / "summary.json").read_text())
    assert summary["policy"] == policy and summary["seeds"] == 2
    if policy == "residual":
        assert read_config(run_dir).task.residual_bound == 0.04
    assert summary["compile_seconds"] > 0 and summary["run_seconds"] > 0
    cache = summary["compilation_cache_dir"]  # conftest.py's, inherited through the environment
    assert cache == os.environ["JAX_COMPILATION_CACHE_DIR"]
    assert summary["xla_flags"] == os.environ.get("XLA_FLAGS", "")
    rows = (run_dir / "curves.csv").read_text().strip().splitlines()
    assert len(rows) == 1 + 2 * 6 and rows[0].endswith(",eval_saturation")
    saturation = np.array(curves["eval_saturation"], float)
    assert saturation.shape == (2, 6) and np.all((saturation >= 0) & (saturation <= 1))
    assert summary["final_saturation_per_seed"] == saturation[:, -1].tolist()
    assert summary["saturated_seeds"] == int(np.sum(saturation[:, -1] >= 0.9))
    events = run_folder.read_tensorboard(run_dir)["actor_saturation/mean"]
    np.testing.assert_allclose([v for _, v, _ in events], saturation.mean(axis=0), rtol=1e-6)
    _check_per_output_records(run_dir, curves, summary, get_policy(policy).action_names)


def _check_per_output_records(run_dir, curves: dict, summary: dict, names: tuple) -> None:
    """Per actor output, by name: shares and centred means in curves.json (averaging to the
    scalar saturation), their last values in summary.json, their seed means in TensorBoard."""
    assert curves["action_names"] == list(names)
    scalars = run_folder.read_tensorboard(run_dir)
    for key, tag, final, low in [
        ("eval_saturation_per_output", "actor_saturation", "final_saturation_per_output", 0),
        ("eval_mean_output", "actor_mean_output", "final_mean_output", -1),
    ]:
        assert list(curves[key]) == list(names)
        values = np.array([curves[key][name] for name in names], float)  # outputs, seeds, evals
        assert values.shape == (len(names), 2, 6) and np.all((values >= low) & (values <= 1))
        assert summary[final] == {name: values[k, :, -1].tolist() for k, name in enumerate(names)}
        for name, per_output in zip(names, values, strict=True):
            events = [v for _, v, _ in scalars[f"{tag}/{name}"]]
            np.testing.assert_allclose(events, per_output.mean(axis=0), rtol=1e-5, atol=1e-6)
    shares = np.array([curves["eval_saturation_per_output"][name] for name in names], float)
    saturation = np.array(curves["eval_saturation"], float)
    np.testing.assert_allclose(shares.mean(axis=0), saturation, rtol=1e-5, atol=1e-6)


@pytest.mark.parametrize(
    "policy, observation_size, action_size", [("residual", 28, 24), ("highly_structured", 26, 16)]
)
def test_load_policy_gives_a_jitted_actor(cli_runs, policy, observation_size, action_size):
    act, env_config = load_policy(cli_runs[policy], seed=1)
    assert env_config.policy == policy
    action = act(jnp.ones(observation_size))
    assert action.shape == (action_size,) and np.all(np.isfinite(np.asarray(action)))
    with pytest.raises(ConfigError, match="seed 5 is out of range"):
        load_policy(cli_runs[policy], seed=5)


def test_an_existing_run_folder_is_refused(cli_runs, capsys):
    before = (cli_runs["structured"] / "curves.json").read_text()
    assert main([f"out_dir={cli_runs['structured']}", *tiny_run("structured")]) == 2
    assert "already exists" in capsys.readouterr().err
    assert (cli_runs["structured"] / "curves.json").read_text() == before


def test_a_buffer_that_does_not_hold_whole_rows_of_envs_is_one_sentence(capsys, tmp_path):
    args = ["policy=direct", f"out_dir={tmp_path / 'run'}", "num_envs=2", "buffer_size=301"]
    assert main(args) == 2
    err = capsys.readouterr().err.strip()
    assert "buffer_size (301) must be a multiple of num_envs (2)" in err
    assert len(err.splitlines()) == 1


@pytest.mark.parametrize(
    "override, message",
    [
        ("policy=trot", "unknown policy 'trot'"),
        ("td3.learnig_rate=1e-3", "did you mean 'td3.learning_rate'"),
        ("totl_steps=10", "did you mean 'total_steps'"),
        ("seeds=abc", "seeds must be an integer"),
        ("seeds=0", "seeds must be at least 1"),
        ("total_steps=-5", "total_steps must be positive"),
        ("td3.learning_rate=0", "td3.learning_rate must be positive"),
        ("td3.learning_rate=fast", "td3.learning_rate"),
        ("ddpg.num_updates=5", "ddpg.* sets the other algorithm: policy=direct trains with TD3"),
        ("early_stop=maybe", "early_stop"),
        ("num_envs=3", "must be a multiple of num_envs"),
        ("updates_per_step=0.3", "got 0.3 x 1 = 0.3"),
        ("updates_per_step=0", "must be a whole number of updates of at least 1"),
        ("updates_per_step=inf", "got inf x 1 = inf"),
        ("physics.xml_path=/nonexistent.xml", "robot XML not found"),
        ("matmul_precision=tf32", "matmul_precision must be one of highest"),
        ("total_steps=1e99", "total_steps must be below 2**31 (an int32 counter), got 1e99"),
    ],
)
def test_bad_input_is_one_sentence_and_exit_code_2(override, message, capsys, tmp_path):
    args = ["policy=direct", f"out_dir={tmp_path / 'run'}", override]
    assert main(args) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and err.startswith("error: ") and len(err.splitlines()) == 1
    assert err.endswith((".", "?"))


def test_help_lists_every_field_with_its_default_and_doc(capsys):
    assert main(["--help"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("usage: python -m mjx_quad.train")
    rows = {key: (default, doc) for key, default, doc in field_help()}
    assert set(rows) == set(FIELDS)
    for key, (default, doc) in rows.items():
        assert doc, f"{key} has no one-line doc"
        assert f"  {key}={default}" in out and doc in out
    assert rows["td3.actor_hidden"][0] == "[400,300]" and rows["early_stop"][0] == "true"


def test_a_run_folder_that_cannot_be_made_is_one_sentence(capsys, tmp_path):
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    assert main(["policy=direct", f"out_dir={blocker / 'run'}"]) == 2
    err = capsys.readouterr().err.strip()
    assert err == f"error: out_dir '{blocker / 'run'}' is inside '{blocker}', which is a file."


def test_a_td3_setting_is_refused_for_the_highly_structured_policy(capsys, tmp_path):
    args = ["policy=highly_structured", "td3.normalize_observations=false"]
    assert main([*args, f"out_dir={tmp_path / 'run'}"]) == 2
    assert "policy=highly_structured trains with one-step DDPG, whose settings are ddpg.*" in (
        capsys.readouterr().err
    )


def test_a_ratio_whose_product_is_whole_up_to_rounding_is_accepted():
    from mjx_quad.run.validation import updates_problem

    assert 1.1 * 50 != 55 and updates_problem(1.1, 50) is None  # 55.00000000000001
    assert updates_problem(0.05, 20) is None and updates_problem(1.5, 4) is None
    assert "= 1.5" in updates_problem(0.5, 3) and "= 0.5" in updates_problem(0.5, 1)


def test_scientific_notation_for_integer_fields():
    cfg = parse_overrides(["total_steps=3e5", "seeds=5", "td3.learning_rate=1e-3"])
    assert cfg.total_steps == 300_000 and cfg.seeds == 5 and cfg.td3.learning_rate == 1e-3


@pytest.mark.slow
def test_the_module_entry_point_exits_2_without_a_traceback(tmp_path):
    proc = subprocess.run(
        [sys.executable, "-m", "mjx_quad.train", "policy=walk", f"out_dir={tmp_path}"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr and "unknown policy 'walk'" in proc.stderr


def test_an_invalid_robot_xml_is_one_sentence(tmp_path, capsys):
    bad = tmp_path / "robot.xml"
    bad.write_text("<mujoco><worldbody><body><geom type='nonsense'/></body></worldbody></mujoco>")
    assert main(["policy=direct", f"out_dir={tmp_path / 'run'}", f"physics.xml_path={bad}"]) == 2
    err = capsys.readouterr().err.strip()
    assert "is invalid" in err and len(err.splitlines()) == 1
    assert not (tmp_path / "run").exists()  # nothing written for a run that never started


@pytest.mark.usefixtures("keep_compilation_cache")
def test_a_compilation_cache_that_cannot_be_made_is_one_sentence(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("JAX_COMPILATION_CACHE_DIR", unusable_cache_folder(tmp_path))
    assert main(["policy=direct", f"out_dir={tmp_path / 'run'}"]) == 2
    err = capsys.readouterr().err.strip()
    assert "cannot be used as a compilation cache" in err and len(err.splitlines()) == 1
    assert not (tmp_path / "run").exists()
