"""The study end to end at a tiny size: the padded program of the direct and structured policies
with a variant group of the structured one, trained, each group's actors put through the
disturbance test on its own env, written and tabulated."""

import json

import pytest

from mjx_quad.analysis.study.pipeline import load_actors, main

pytestmark = pytest.mark.slow  # a TD3 program and the groups' disturbance test compile

TINY = [
    *("--policies", "direct,structured", "--seeds", "1", "--total-steps", "200"),
    *("--eval-every", "100", "--num-envs", "2", "--episode-steps", "40"),
    *("--cost-functions", "early_stop", "--variants", "box=wide"),
]


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    out = tmp_path_factory.mktemp("study")
    main([*TINY, "--out", str(out)])
    return out, json.loads((out / "results.json").read_text())["policies"]


def test_both_td3_policies_train_in_one_padded_program(study):
    out, results = study
    direct, structured = results["direct"], results["structured"]
    assert direct["program"] == structured["program"] == "direct+structured"
    assert direct["chunk_end_s"] == structured["chunk_end_s"]  # one program, one clock
    assert list(direct["runs"]) == ["early_stop"]  # the box variant is the structured policy's
    assert len(direct["action_names"]) == 8
    assert len(direct["runs"]["early_stop"]["eval_saturation_per_output"][0][0]) == 8
    # the stored actors are the policies' own, cut from the padded ones (whose unused outputs
    # kept zero weights, or the cut would have refused)
    actors = load_actors(out / "best_actors.npz")
    kernel = actors["direct"]["early_stop"]["params"]["mlp"]["layer_2"]["kernel"]
    assert kernel.shape[-1] == 8
    assert actors["structured"]["early_stop"]["params"]["mlp"]["layer_2"]["kernel"].shape[-1] == 20


def test_every_group_is_trained_and_recorded_with_its_settings(study):
    result = study[1]["structured"]
    assert list(result["runs"]) == ["early_stop", "early_stop_box_wide"]
    wide = result["runs"]["early_stop_box_wide"]
    assert wide["changes"] == {"box": "wide"} and wide["early_stop"]
    assert result["runs"]["early_stop"]["changes"] == {}
    assert len(result["action_names"]) == 20
    for run in result["runs"].values():
        assert len(run["eval_returns"][0]) == 2  # one seed, two evaluations
        assert len(run["eval_saturation_per_output"][0][0]) == 20


def test_each_variant_group_is_evaluated_on_the_env_its_settings_name(study):
    result = study[1]["structured"]
    assert result["evaluation"]["trained_with"] == "early_stop"
    assert list(result["variant_evaluations"]) == ["early_stop_box_wide"]
    torso = result["variant_evaluations"]["early_stop_box_wide"]["torso"]
    assert torso["seeds"] == 1 and torso["cot"]["mean"] is not None
    # the two groups' untrained actors are the same (same seed, no update in 200 steps), so
    # only the box differs between their disturbance tests
    assert torso["std_pitch"] != result["evaluation"]["torso"]["std_pitch"]


def test_the_table_lists_each_group_and_its_disturbance_test(study):
    out, _ = study
    table = (out / "table2.md").read_text()
    assert "| structured | early_stop_box_wide | normalized |" in table
    assert "| policy | runs | std of pitch (rad) | COT |" in table
    assert table.count("| structured | early_stop_box_wide |") == 2
