"""Table II bookkeeping of benchmarks/rise_steps.py on synthetic curves (no training)."""

import json
import sys
from pathlib import Path

import numpy as np
import pytest


@pytest.fixture(scope="module")
def rise_steps():
    from benchmarks import rise_steps

    return rise_steps


META = {
    "device": "test",
    "seeds": 2,
    "total_steps": 20_000,
    "num_envs": 1,
    "physics_dt": 0.005,
    "substeps": 2,
}


def synthetic_result(rise_steps) -> dict:
    steps = [[5000, 10000, 15000, 20000]] * 2
    result = {
        "config": {"eval_every": 5000},
        "compile_s": 1.0,
        "chunk_end_s": [10.0, 20.0, 30.0, 40.0],
        "runs": {
            # seed means: 300, 650, 720, 800 -> rise at the third evaluation (15000 steps, 30 s)
            "early_stop": {
                "eval_steps": steps,
                "eval_returns": [[200, 600, 740, 900], [400, 700, 700, 700]],
            },
        },
        "evaluation": None,
    }
    result["table"] = {"early_stop": rise_steps.curve_table(result, "early_stop")}
    return result


def test_rise_step_rise_time_and_highest_reward(rise_steps):
    table = synthetic_result(rise_steps)["table"]["early_stop"]
    assert table["rise_steps"] == 15000 and table["rise_time_s"] == 30.0
    assert table["rise_steps_per_seed"] == [15000, 10000]
    assert table["highest_reward"] == pytest.approx(800.0)
    assert table["highest_reward_per_seed"] == [900, 700]


def test_partial_runs_merge_into_the_table_and_figure(rise_steps, tmp_path):
    result = synthetic_result(rise_steps)
    (tmp_path / "results.json").write_text(
        json.dumps({"meta": META, "policies": {"highly_structured": result}})
    )
    partial = {
        "cost_functions": ["early_stop"],
        "compile_s": 2.0,
        "chunk_end_s": [5.0],
        "eval_steps": [[5000], [5000]],
        "eval_returns": [[10.0], [30.0]],
    }
    (tmp_path / "partial_direct.json").write_text(json.dumps(partial))
    merged = rise_steps.load_results([str(tmp_path / "results.json")])
    assert set(merged["policies"]) == {"highly_structured", "direct"}
    text = rise_steps.markdown(merged)
    assert "direct: test, 2 seeds x 20000 env steps" in text and "cut off after 1 of 4" in text
    assert "| rise steps (x1e5), early stop | — | 2.6 | 0.15 | 0.6 |" in text
    rise_steps.figures(merged, tmp_path)
    assert (tmp_path / "fig3_learning_curves.png").read_bytes()[:4] == b"\x89PNG"
    assert np.isclose(merged["policies"]["direct"]["table"]["early_stop"]["highest_reward"], 20.0)


def test_bad_flags_fail_with_one_sentence(rise_steps, capsys):
    with pytest.raises(SystemExit) as exit_info:
        rise_steps.check_args(rise_steps.parse_args(["--policies", "walk", "--seeds", "1"]))
    assert exit_info.value.code == 2
    err = capsys.readouterr().err
    assert err.startswith("error: unknown policy 'walk'") and err.count("\n") == 1


def test_concurrent_run_gives_each_policy_every_flag(rise_steps):
    argv = [
        "--policies", "direct,highly_structured", "--seeds", "3", "--total-steps", "2e4",
        "--num-envs", "5", "--updates-per-step", "0.5", "--eval-every", "10000",
        "--cost-functions", "early_stop", "--physics-dt", "0.005", "--substeps", "2",
        "--solver-iterations", "5", "--ls-iterations", "6", "--implicit-damping",
        "--xml-path", "robot.xml", "--episode-steps", "500", "--seed", "7", "--out", "o",
        "--concurrent",
    ]  # fmt: skip
    parent = rise_steps.parse_args(argv)
    command = rise_steps.policy_command(parent, "direct")
    assert command[1].endswith("rise_steps.py")
    child = rise_steps.parse_args(command[2:])
    assert vars(child) == vars(parent) | {
        "policies": "direct",
        "out": str(Path("o") / "direct"),
        "concurrent": False,
    }
    # flags left to the backend's defaults stay unset in the child as well
    unset = rise_steps.parse_args(["--concurrent"])
    child = rise_steps.parse_args(rise_steps.policy_command(unset, "direct")[2:])
    assert child.seeds is None and child.total_steps is None


def test_concurrent_processes_share_the_device_and_a_failure_names_its_log(
    rise_steps, tmp_path, monkeypatch, capsys
):
    monkeypatch.delenv("XLA_PYTHON_CLIENT_PREALLOCATE", raising=False)
    show = "import os; print(os.environ['XLA_PYTHON_CLIENT_PREALLOCATE'])"
    slow = "import time; time.sleep(1.5)"
    wall = rise_steps.run_processes(
        {"slow": [sys.executable, "-c", slow], "a": [sys.executable, "-c", show]}, tmp_path
    )
    assert set(wall) == {"slow", "a"} and wall["a"] < wall["slow"] - 0.5  # each its own end
    assert (tmp_path / "a.log").read_text() == "false\n"
    commands = {"ok": [sys.executable, "-c", "pass"], "bad": [sys.executable, "-c", "exit(3)"]}
    with pytest.raises(SystemExit) as exit_info:
        rise_steps.run_processes(commands, tmp_path)
    assert exit_info.value.code == 1
    err = capsys.readouterr().err
    assert err.startswith("error: training failed for bad (exit status 3") and err.count("\n") == 1
    assert str(tmp_path / "bad.log") in err


def test_concurrent_needs_two_policies(rise_steps, capsys):
    with pytest.raises(SystemExit) as exit_info:
        rise_steps.check_args(rise_steps.parse_args(["--policies", "direct", "--concurrent"]))
    assert exit_info.value.code == 2
    assert capsys.readouterr().err == "error: --concurrent needs at least two policies.\n"
