"""`benchmarks/gaits.py` (`mjx_quad.analysis.study.gait_study`): which speeds a gait reaches, its
table row, and its flags."""

import numpy as np
import pytest
from helpers import hand_set_actor, one_sentence_exit

from mjx_quad.analysis.study import gait_study
from mjx_quad.learn.config import TrainConfig


def test_a_speed_is_reached_without_a_fall_within_ten_percent():
    speeds = [1.0, 2.0, 4.0]
    runs = {
        "mean_speed": np.array([[0.95, 1.79, 4.3], [1.2, 2.0, 3.5]]),
        "fallen_steps": np.array([[0, 0, 0], [0, 3, 0]]),
    }
    expected = np.array([[True, False, True], [False, False, False]])
    np.testing.assert_array_equal(gait_study.reached(runs, speeds), expected)


def row(**changes) -> dict:
    base = {
        "policy": "highly_structured",
        "gait": "pace",
        "seeds": 32,
        "highest_reward_iqm": (812.0, 790.0, 830.0),
        "rise_steps_iqm": (30000.0, 25000.0, 40000.0),
        "never_reached_share": 0.125,
        "cot": 5.25,
        "std_pitch": 0.1,
        "disturbance_falls": 2,
        "share_reaching": [1.0, 0.5],
        "median_speed": [1.02, 1.9],
    }
    return base | changes


def test_the_table_has_one_line_per_gait_with_each_speeds_share():
    fallen = row(gait="bound", never_reached_share=1.0, rise_steps_iqm=(3e5, 3e5, 3e5))
    table = gait_study.markdown([row(), row(gait="learned", cot=None), fallen], [1.0, 2.0])
    lines = table.splitlines()
    assert "| 812 [790–830] | — | 100% |" in lines[4]  # no seed reached 700: no rise figure
    assert len(lines) == 5 and lines[0].startswith("| policy | gait | seeds | highest reward IQM")
    learning = "| 812 [790–830] | 3e+04 [2.5e+04–4e+04] | 12% | 5.25 | 0.1 |"
    assert f"| highly_structured | pace | 32 {learning}" in lines[2]
    assert lines[2].endswith("| 100% (1.02) | 50% (1.90) |")
    assert "| n/a |" in lines[3]


@pytest.mark.parametrize(
    "argv, message",
    [
        (
            ["--gaits", "trot,gallop"],
            "--gaits must list gaits of trot, pace, bound, pronk, learned",
        ),
        (["--speeds", "1,fast"], "--speeds must be a comma list of numbers"),
        (["--speeds", "0,2"], "--speeds must list positive speeds"),
    ],
)
def test_bad_flags_are_one_sentence(argv, message, capsys):
    assert message in one_sentence_exit(capsys, gait_study.parse_args, argv)


def test_each_gait_trains_with_the_studys_checked_flags(tmp_path):
    argv = ["--gaits", "learned", "--seeds", "3", "--matmul-precision", "tensorfloat32"]
    study = gait_study.study_args(gait_study.parse_args([*argv, "--out", str(tmp_path)]), "learned")
    assert (study.policies, study.gait, study.cost_functions) == (
        "highly_structured",
        "learned",
        "early_stop",
    )
    assert (
        study.seeds == 3 and study.total_steps == 300_000 and study.out == str(tmp_path / "learned")
    )
    assert study.matmul_precision == "tensorfloat32"


def test_the_residual_policy_trains_each_gait_at_its_algorithms_envs(tmp_path):
    """Table II's envs per run unless --num-envs is given: TD3 (residual) 1, one-step DDPG 10."""
    from mjx_quad.analysis.study import protocol

    def envs(*argv):
        args = gait_study.parse_args([*argv, "--out", str(tmp_path)])
        study = gait_study.study_args(args, "trot")
        return study.policies, protocol.train_config(study, study.policies).num_envs

    assert envs("--policy", "residual") == ("residual", 1)
    assert envs() == ("highly_structured", 10)
    assert envs("--policy", "residual", "--num-envs", "4") == ("residual", 4)


@pytest.mark.slow
def test_the_hand_set_trot_runs_at_every_speed_faster_for_faster_targets():
    cfg = TrainConfig(policy="highly_structured")
    runs = gait_study.speed_runs(cfg, hand_set_actor(2), [1.0, 3.0], seconds=3.0)
    assert runs["mean_speed"].shape == runs["fallen_steps"].shape == (2, 2)
    np.testing.assert_array_equal(runs["fallen_steps"], 0)
    assert np.all(runs["mean_speed"][:, 1] > runs["mean_speed"][:, 0] + 0.5)
    np.testing.assert_allclose(runs["mean_speed"][0], runs["mean_speed"][1])  # same actor
