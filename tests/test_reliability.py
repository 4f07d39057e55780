"""Exact resume after SIGKILL or SIGTERM, non-finite parameters, damaged or mismatched checkpoints.

The quarantine of a non-finite env is tested in test_trainer.py (it shares a compiled run).
"""

import json
import os
import shutil
import signal

import jax
import jax.numpy as jnp
import numpy as np
import orbax.checkpoint as ocp
import pytest
from command_line_runs import tiny_run
from helpers import checkpoint_steps, damage_checkpoint

from mjx_quad.learn.agents.one_step_ddpg import OneStepDDPGConfig
from mjx_quad.learn.config import TrainConfig
from mjx_quad.learn.make_train import make_train
from mjx_quad.run import run_folder
from mjx_quad.run.train_command import (
    StopRequest,
    TrainingFault,
    check_finite,
    main,
    stop_on_signals,
)
from mjx_quad.sim.env import TaskConfig

pytestmark = pytest.mark.slow  # every test here compiles a whole training program or rollout


def best_actor(run_dir):
    with ocp.StandardCheckpointer() as checkpointer:
        return checkpointer.restore((run_dir / "best_policy").resolve())["actor"]


def tensorboard_scalars(run_dir) -> dict[str, list[tuple[int, float]]]:
    """tag -> (step, value) of every scalar the run wrote to TensorBoard."""
    return {
        tag: [(step, value) for step, value, _ in events]
        for tag, events in run_folder.read_tensorboard(run_dir).items()
    }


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


def test_sigterm_stops_at_a_chunk_end_and_resume_gives_the_uninterrupted_result(
    uninterrupted, tmp_path, capfd, monkeypatch
):
    """SIGTERM while chunk 2's TensorBoard event is written, which is also lost (as a killed
    tensorboardX queue once lost one on the GPU): the run ends after chunk 2's checkpoint with
    one sentence and exit code 143, and `resume=` ends as if never stopped, events included."""
    run_dir = tmp_path / "terminated"
    write_tensorboard = run_folder.write_tensorboard
    calls = []

    def terminate_and_lose_the_second_event(*args):
        calls.append(args)
        if len(calls) == 2:
            assert isinstance(signal.getsignal(signal.SIGTERM), StopRequest)  # or pytest dies
            os.kill(os.getpid(), signal.SIGTERM)
        else:
            write_tensorboard(*args)

    handlers = [signal.getsignal(s) for s in (signal.SIGTERM, signal.SIGINT)]
    monkeypatch.setattr(run_folder, "write_tensorboard", terminate_and_lose_the_second_event)
    assert main([f"out_dir={run_dir}", *tiny_run("highly_structured")]) == 128 + 15
    assert capfd.readouterr().err.strip().splitlines()[-2:] == [
        "SIGTERM: stopping after the chunk in progress is checkpointed (send it again to stop "
        "at once)",
        f"error: SIGTERM stopped the run with 2 of 6 chunks checkpointed: continue it with "
        f"resume={run_dir}.",
    ]
    assert [signal.getsignal(s) for s in (signal.SIGTERM, signal.SIGINT)] == handlers
    assert checkpoint_steps(run_dir) == [1, 2]
    assert [step for step, _ in tensorboard_scalars(run_dir)["eval_return/mean"]] == [40]

    monkeypatch.setattr(run_folder, "write_tensorboard", write_tensorboard)
    assert main([f"resume={run_dir}", "progress=false"]) == 0
    whole = json.loads((uninterrupted / "curves.json").read_text())
    resumed = json.loads((run_dir / "curves.json").read_text())
    for key in ("eval_returns", "best_return", "eval_steps"):
        assert resumed[key] == whole[key], key
    scalars = tensorboard_scalars(run_dir)
    returns = np.asarray(whole["eval_returns"], np.float32)
    steps = [40 * (i + 1) for i in range(returns.shape[1])]
    assert scalars["eval_return/seed_1"] == list(zip(steps, returns[1], strict=True))
    np.testing.assert_allclose(
        [value for _, value in scalars["best_return/mean"]],
        np.mean(np.maximum.accumulate(returns, axis=1), axis=0),
        rtol=1e-6,
    )
    assert scalars["best_return/mean"][-1][1] == pytest.approx(np.mean(whole["best_return"]))


def test_a_signal_is_noted_and_the_next_one_gets_the_default_action(tmp_path):
    handlers = [signal.getsignal(s) for s in (signal.SIGTERM, signal.SIGINT)]
    with stop_on_signals() as request:
        assert signal.getsignal(signal.SIGINT) is request
        request(signal.SIGINT, None)
        assert request.received is signal.SIGINT
        assert [signal.getsignal(s) for s in (signal.SIGTERM, signal.SIGINT)] == [
            signal.SIG_DFL,
            signal.SIG_DFL,
        ]
    assert [signal.getsignal(s) for s in (signal.SIGTERM, signal.SIGINT)] == handlers
    error = request.error(tmp_path, 0, 6)
    assert error.exit_code == 130
    assert str(error) == (
        "SIGINT stopped the run before its first checkpoint, so there is nothing to resume: "
        f"start it again (out_dir={tmp_path} overwrite=true reuses the folder)"
    )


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


def resume_edited(run, run_dir, edits: dict[str, str], capsys) -> str:
    """Copy `run` to `run_dir`, make each edit of its config.yaml, resume: exit code 2 and
    stderr's one line."""
    shutil.copytree(run, run_dir)
    config = (run_dir / "config.yaml").read_text()
    for old, new in edits.items():
        assert old in config
        config = config.replace(old, new)
    (run_dir / "config.yaml").write_text(config)
    assert main([f"resume={run_dir}", "progress=false"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    return err


def test_mismatched_checkpoint_is_reported(uninterrupted, tmp_path, capsys):
    err = resume_edited(uninterrupted, tmp_path / "mismatch", {"seeds: 2": "seeds: 3"}, capsys)
    assert "does not match this run's config" in err


SCALED_GRID = {"eval_every: 40": "eval_every: 60", "total_steps: 240": "total_steps: 360"}


@pytest.mark.parametrize(
    "policy, edits, held",
    [
        # 6 chunks of TD3 made 240 env steps per run, not 360
        (
            "structured",
            SCALED_GRID,
            "holds 240 env steps per run where 6 chunks of this config make 360",
        ),
        # one-step DDPG's rounds end past each target, by less than a round of 2 x 20 steps
        (
            "highly_structured",
            SCALED_GRID,
            "env steps per run where 6 chunks of this config make 360–399",
        ),
    ],
)
def test_a_config_edited_without_changing_shapes_is_refused_on_resume(
    cli_runs, tmp_path, capsys, policy, edits, held
):
    """Every shape stays, so the checkpoint restores, but its counters are not those of its
    chunks under the edited config: going on would put TD3 in the wrong phase and the curve
    points off the grid."""
    run_dir = tmp_path / "edited"
    err = resume_edited(cli_runs[policy], run_dir, edits, capsys)
    assert err.startswith(f"error: checkpoint {run_dir}/checkpoints/6 holds ")
    assert err.endswith(f"{held}: was config.yaml edited after the run started?")


def test_an_invalid_edited_config_is_one_sentence_on_resume(uninterrupted, tmp_path, capsys):
    err = resume_edited(
        uninterrupted, tmp_path / "invalid", {"eval_every: 40": "eval_every: 0"}, capsys
    )
    assert err == "error: config.yaml holds an invalid config: eval_every must be positive, got 0."


def test_non_finite_parameters_stop_the_run_naming_the_seed():
    cfg = TrainConfig(
        policy="highly_structured",
        seeds=3,
        total_steps=100,
        eval_every=100,
        num_envs=1,
        ddpg=OneStepDDPGConfig(critic_hidden=(4,)),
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
