"""The planner's action changes: each does what its name says, the command line runs a study's
actors (two seeds that output the hand-set trot) under every change, and bad input is one
sentence."""

import dataclasses
import json

import jax.numpy as jnp
import numpy as np
import pytest
from helpers import one_sentence_exit

from mjx_quad.analysis.study import action_changes
from mjx_quad.analysis.study.pipeline import save_actors
from mjx_quad.learn.config import TrainConfig
from mjx_quad.sim.controllers import planner


def test_each_change_does_what_its_name_says():
    actions = jnp.full((2, 19), 0.25)  # two seeds of a learned gait: 16 parameters and 3 offsets
    stacked = np.asarray(action_changes.changed_actions(actions))
    changed = dict(zip(action_changes.CHANGES, stacked, strict=True))
    np.testing.assert_array_equal(changed["as learned"], actions)
    np.testing.assert_array_equal(changed["every gain at its top"][:, :4], 1.0)
    np.testing.assert_array_equal(changed["every gain at its top"][:, 4:], 0.25)
    damped = changed["both dampings at their top"]
    np.testing.assert_array_equal(damped[:, :4], [[0.25, 0.25, 1.0, 1.0]] * 2)
    np.testing.assert_allclose(changed["k_T halved"][:, 15] + 0.1, 0.5 * (0.25 + 0.1))
    np.testing.assert_array_equal(changed["k_T at its floor (0.1)"][:, 15], 0.0)
    hand_set = changed["the hand-set trot's action"]
    np.testing.assert_allclose(hand_set[:, :16], np.tile(planner.reference_action(), (2, 1)))
    np.testing.assert_array_equal(hand_set[:, 16:], 0.25)  # a learned gait keeps its offsets
    one_change = np.delete(changed["k_T halved"], 15, axis=1)
    np.testing.assert_array_equal(one_change, 0.25)


@pytest.fixture
def trot_study(tmp_path):
    """A highly structured study whose two seeds' actors output the hand-set trot at any v_d."""
    cfg = TrainConfig(policy="highly_structured")
    result = {"policy": cfg.policy, "config": dataclasses.asdict(cfg), "runs": {"early_stop": {}}}
    (tmp_path / "results.json").write_text(json.dumps({"policies": {cfg.policy: result}}))
    a = np.clip(np.asarray(planner.reference_action(), np.float64), 1e-6, 1 - 1e-6)
    bias = np.tile(np.log(a / (1 - a)), (2, 1))  # sigmoid(bias) = the hand-set action
    actor = {"params": {"linear": {"kernel": np.zeros((2, 1, 16)), "bias": bias}}}
    save_actors({cfg.policy: {"early_stop": actor}}, tmp_path / "best_actors.npz")
    return tmp_path


def test_the_command_line_runs_every_change_on_every_seed(trot_study, capsys):
    action_changes.main(["--study", str(trot_study), "--seconds", "1"])
    lines = capsys.readouterr().out.strip().splitlines()
    assert lines[0].startswith("trot at v_d = 3 m/s for 1 s")
    assert len(lines) == 3 + len(action_changes.CHANGES)
    changes = json.loads((trot_study / "action_changes.json").read_text())["changes"]
    learned, hand_set = changes["as learned"], changes["the hand-set trot's action"]
    assert learned["fallen_seeds"] == hand_set["fallen_seeds"] == 0 and learned["seeds"] == 2
    assert learned["median_mean_speed"] == pytest.approx(hand_set["median_mean_speed"], abs=1e-3)
    assert learned["median_mean_speed"] > 1.0  # it trots off within the first second
    floor = changes["k_T at its floor (0.1)"]["median_mean_speed"]
    assert abs(floor - learned["median_mean_speed"]) > 0.1  # the change reaches the physics
    # the hand-set trot decodes to its docstring's figures at 3 m/s: T_st 0.13 s, T_sw 0.275 s
    planned = hand_set["median_planner"]
    assert planned["t_stance"] == pytest.approx(0.13, abs=0.005)
    assert planned["t_swing"] == pytest.approx(0.275, abs=1e-4)
    assert planned["k_theta"] == pytest.approx(290.0, rel=1e-3)
    assert changes["k_T at its floor (0.1)"]["median_planner"]["t_swing"] == pytest.approx(0.025)


def test_bad_input_is_one_sentence(trot_study, capsys):
    slow = ["--study", str(trot_study), "--velocity", "0"]
    assert "must be positive" in one_sentence_exit(capsys, action_changes.main, slow)
    save_actors({"direct": {"early_stop": {"w": np.zeros((2, 3))}}}, trot_study / "best_actors.npz")
    (trot_study / "results.json").write_text(json.dumps({"policies": {"direct": {}}}))
    wrong = one_sentence_exit(capsys, action_changes.main, ["--study", str(trot_study)])
    assert "no early-stop actors of the highly_structured policy" in wrong
