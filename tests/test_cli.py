"""The command line end to end: every policy writes a full run folder; bad input exits 2."""

import json
import subprocess
import sys

import jax.numpy as jnp
import numpy as np
import pytest

from mjx_quad.cli_config import ConfigError, parse_overrides
from mjx_quad.run_folder import load_policy
from mjx_quad.train import main

TINY = [
    "task.episode_steps=20",
    "total_steps=40",
    "eval_every=20",
    "num_envs=2",
    "eval_episodes=2",
    "random_steps=10",
    "buffer_size=100",
    "seeds=2",
    "agent.batch_size=8",
    "agent.actor_hidden=[16]",
    "agent.critic_hidden=[16]",
    "agent.ddpg_updates=2",
    "progress=false",
]
RUN_FILES = [
    "config.yaml",
    "curves.json",
    "curves.csv",
    "summary.json",
    "learning_curve.png",
    "best_policy",
    "tb",
]


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """One tiny CLI run per policy (module-scoped: each compiles once)."""
    root = tmp_path_factory.mktemp("runs")
    out = {}
    for policy in ("direct", "structured", "highly_structured"):
        run_dir = root / policy
        assert main([f"policy={policy}", f"out_dir={run_dir}", *TINY]) == 0
        out[policy] = run_dir
    return out


@pytest.mark.parametrize("policy", ["direct", "structured", "highly_structured"])
def test_a_cli_run_writes_every_file(runs, policy, capsys):
    run_dir = runs[policy]
    for name in RUN_FILES:
        assert (run_dir / name).exists(), name
    assert list((run_dir / "tb").glob("events.out.tfevents.*"))
    assert (run_dir / "learning_curve.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    curves = json.loads((run_dir / "curves.json").read_text())
    assert curves["grid_steps"] == [20, 40] and len(curves["eval_returns"]) == 2
    summary = json.loads((run_dir / "summary.json").read_text())
    assert summary["policy"] == policy and summary["seeds"] == 2
    assert summary["compile_seconds"] > 0 and summary["run_seconds"] > 0
    rows = (run_dir / "curves.csv").read_text().strip().splitlines()
    assert len(rows) == 1 + 2 * 2


@pytest.mark.parametrize("policy, action_size", [("direct", 8), ("highly_structured", 16)])
def test_load_policy_gives_a_jitted_actor(runs, policy, action_size):
    act, env_config = load_policy(runs[policy], seed=1)
    assert env_config.policy == policy
    action = act(jnp.ones(26))
    assert action.shape == (action_size,) and np.all(np.isfinite(np.asarray(action)))
    with pytest.raises(ConfigError, match="seed 5 is out of range"):
        load_policy(runs[policy], seed=5)


def test_an_existing_run_folder_is_refused(runs, capsys):
    before = (runs["direct"] / "curves.json").read_text()
    assert main(["policy=direct", f"out_dir={runs['direct']}", *TINY]) == 2
    assert "already exists" in capsys.readouterr().err
    assert (runs["direct"] / "curves.json").read_text() == before


@pytest.mark.parametrize(
    "override, message",
    [
        ("policy=trot", "unknown policy 'trot'"),
        ("agnet.lr=1e-3", "did you mean 'agent.lr'"),
        ("totl_steps=10", "did you mean 'total_steps'"),
        ("seeds=abc", "seeds must be an integer"),
        ("seeds=0", "seeds must be at least 1"),
        ("total_steps=-5", "total_steps must be positive"),
        ("agent.lr=0", "agent.lr must be positive"),
        ("agent.lr=fast", "agent.lr"),
        ("early_stop=maybe", "early_stop"),
        ("num_envs=3", "must be a multiple of num_envs"),
        ("physics.xml_path=/nonexistent.xml", "robot XML not found"),
    ],
)
def test_bad_input_is_one_sentence_and_exit_code_2(override, message, capsys, tmp_path):
    args = ["policy=direct", f"out_dir={tmp_path / 'run'}", override]
    assert main(args) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and err.startswith("error: ") and len(err.splitlines()) == 1


def test_scientific_notation_for_integer_fields():
    cfg = parse_overrides(["total_steps=3e5", "seeds=5", "agent.lr=1e-3"])
    assert cfg.total_steps == 300_000 and cfg.seeds == 5 and cfg.agent.lr == 1e-3


def test_the_module_entry_point_exits_2_without_a_traceback(tmp_path):
    proc = subprocess.run(
        [sys.executable, "-m", "mjx_quad.train", "policy=walk", f"out_dir={tmp_path}"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr and "unknown policy 'walk'" in proc.stderr
