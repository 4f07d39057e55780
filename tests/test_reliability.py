"""Exact resume after SIGKILL, non-finite parameters, damaged or mismatched checkpoints.

The quarantine of a non-finite env is tested in test_trainer.py (it shares a compiled run).
"""

import json
import shutil

import jax
import jax.numpy as jnp
import numpy as np
import orbax.checkpoint as ocp
import pytest
from conftest import checkpoint_steps, damage_checkpoint

from mjx_quad.config import AgentConfig, TrainConfig
from mjx_quad.env import TaskConfig
from mjx_quad.train import TrainingFault, check_finite, main
from mjx_quad.trainer import make_train


def best_actor(run_dir):
    with ocp.StandardCheckpointer() as checkpointer:
        return checkpointer.restore((run_dir / "best_policy").resolve())["actor"]


@pytest.fixture(scope="module")
def uninterrupted(cli_runs):
    return cli_runs["highly_structured"]


def test_sigkill_then_resume_gives_the_uninterrupted_result(uninterrupted, killed_run):
    """`python -m mjx_quad.train` SIGKILLed after its second checkpoint, then `resume=`."""
    run_dir = killed_run["run_dir"]
    assert killed_run["alive"], "the run ended before it could be killed"
    assert not killed_run["finished"]  # it really died mid-run

    resume = killed_run["resume"]
    assert resume.returncode == 0, resume.stderr[-2000:]
    whole = json.loads((uninterrupted / "curves.json").read_text())
    resumed = json.loads((run_dir / "curves.json").read_text())
    for key in ("eval_returns", "train_returns", "best_return", "env_steps", "eval_steps"):
        assert resumed[key] == whole[key], key
    for x, y in zip(
        jax.tree.leaves(best_actor(uninterrupted)),
        jax.tree.leaves(best_actor(run_dir)),
        strict=True,
    ):
        np.testing.assert_array_equal(x, y)
    summary = json.loads((run_dir / "summary.json").read_text())
    assert summary["resumed_at_chunk"] >= 2


def test_resume_refuses_extra_overrides(uninterrupted, capsys):
    assert main([f"resume={uninterrupted}", "seeds=3"]) == 2
    assert "resume takes the run's saved config: drop seeds=3" in capsys.readouterr().err


def test_missing_checkpoint_is_reported(uninterrupted, tmp_path, capsys):
    shutil.copy(uninterrupted / "config.yaml", tmp_path / "config.yaml")
    assert main([f"resume={tmp_path}"]) == 2
    err = capsys.readouterr().err
    assert "has no checkpoints to resume from" in err and len(err.strip().splitlines()) == 1
    assert main([f"resume={tmp_path / 'nowhere'}"]) == 2
    assert "is not a run folder" in capsys.readouterr().err


def test_a_damaged_newest_checkpoint_is_set_aside_and_the_one_before_resumes(
    uninterrupted, tmp_path, capsys
):
    run_dir = tmp_path / "damaged_newest"
    shutil.copytree(uninterrupted, run_dir)
    steps = checkpoint_steps(run_dir)
    newest = steps[-1]
    damage_checkpoint(run_dir, newest)
    assert main([f"resume={run_dir}", "progress=false"]) == 0
    err = capsys.readouterr().err
    assert f"checkpoints/{newest} is damaged" in err
    assert f"resuming after chunk {newest - 1}" in err
    assert [p.name for p in (run_dir / "damaged_checkpoints").iterdir()] == [str(newest)]
    assert checkpoint_steps(run_dir) == steps  # the newest chunk saved again, the older ones kept
    whole = json.loads((uninterrupted / "curves.json").read_text())
    resumed = json.loads((run_dir / "curves.json").read_text())
    assert resumed["eval_returns"] == whole["eval_returns"]
    summary = json.loads((run_dir / "summary.json").read_text())
    assert summary["resumed_at_chunk"] == newest - 1 and len(summary["damaged_checkpoints"]) == 1


def test_no_readable_checkpoint_is_one_sentence_and_moves_nothing(uninterrupted, tmp_path, capsys):
    run_dir = tmp_path / "damaged_all"
    shutil.copytree(uninterrupted, run_dir)
    steps = checkpoint_steps(run_dir)
    for step in steps:
        damage_checkpoint(run_dir, step)
    assert main([f"resume={run_dir}", "progress=false"]) == 2
    err = capsys.readouterr().err
    assert f"checkpoints/{steps[-1]} is damaged" in err
    assert len(err.strip().splitlines()) == 1
    assert checkpoint_steps(run_dir) == steps and not (run_dir / "damaged_checkpoints").exists()


def test_mismatched_checkpoint_is_reported(uninterrupted, tmp_path, capsys):
    run_dir = tmp_path / "mismatch"
    shutil.copytree(uninterrupted, run_dir)
    config = (run_dir / "config.yaml").read_text().replace("seeds: 2", "seeds: 3")
    (run_dir / "config.yaml").write_text(config)
    assert main([f"resume={run_dir}", "progress=false"]) == 2
    assert "does not match this run's config" in capsys.readouterr().err


def test_non_finite_parameters_stop_the_run_naming_the_seed():
    cfg = TrainConfig(
        policy="highly_structured",
        seeds=3,
        total_steps=100,
        eval_every=100,
        num_envs=1,
        agent=AgentConfig(critic_hidden=(4,)),
        task=TaskConfig(episode_steps=100),
    )
    training = make_train(cfg)
    keys = jnp.stack([jax.random.PRNGKey(i) for i in range(3)])
    state = jax.vmap(training.init)(keys)
    check_finite(state, 0, cfg)
    actor = state.agent.actor_params
    broken = jax.tree.map(lambda x: x.at[1].set(jnp.nan), actor)
    state = state.replace(agent=state.agent.replace(actor_params=broken))
    with pytest.raises(TrainingFault, match="seed 1 has non-finite"):
        check_finite(state, 4, cfg)
