"""`benchmarks/planner_comparison.py`: planner policies side by side from their gait studies and
push sweeps, each figure with its interval over seeds."""

import json

import numpy as np
import pytest
from helpers import one_sentence_exit

from mjx_quad.analysis import seed_statistics
from mjx_quad.analysis.study import planner_policies as planner_comparison

SPEEDS = [4.5, 5.0]


def write_study(root, policy: str, rewards, rises, speeds, fallen, survived, cots) -> str:
    """A gait study folder as gaits.py and push_sweep.py write it, with these per-seed values."""
    folder = root / policy
    (folder / "trot").mkdir(parents=True)
    row = {"gait": "trot", "per_seed": {"mean_speed": speeds, "fallen_steps": fallen}}
    (folder / "gaits.json").write_text(json.dumps({"speeds": SPEEDS, "gaits": [row]}))
    result = {
        "config": {"total_steps": 300_000},
        "table": {"early_stop": {"highest_reward_per_seed": rewards, "rise_steps_per_seed": rises}},
        "evaluation": {"torso": {"per_seed": [{"cot": c} for c in cots]}},
    }
    (folder / "trot" / "results.json").write_text(json.dumps({"policies": {policy: result}}))
    config = {"magnitudes": [60.0, 100.0], "durations": [0.5, 1.0], "directions": ["backward"]}
    survival = [[[seed_statistics.share_interval(s) for s in d] for d in a] for a in survived]
    summary = {"cases": {"survived_per_seed": survived, "survival": survival}}
    push = {"config": config, "policies": {policy: {"summary": summary}}}
    (folder / "trot" / "push_sweep.json").write_text(json.dumps(push))
    return str(folder)


@pytest.fixture
def two_policies(tmp_path):
    # 4 seeds each; survived: directions x durations x magnitudes x seeds
    planner = write_study(
        tmp_path,
        "highly_structured",
        [800, 820, 840, 860],
        [20_000, 30_000, None, 40_000],
        [[4.2, 3.5], [4.4, 3.6], [3.0, 3.4], [4.6, 3.3]],
        [[0, 0], [0, 0], [5, 0], [0, 0]],
        [[[[1, 1, 1, 1], [1, 1, 0, 0]], [[1, 1, 1, 0], [0, 0, 0, 1]]]],
        [5.0, 6.0, 7.0, 8.0],
    )
    residual = write_study(
        tmp_path,
        "residual",
        [850, 870, 880, 900],
        [5000, 5000, 5000, 5000],
        [[4.5, 4.8], [4.4, 4.7], [4.3, 4.6], [4.6, 5.2]],
        [[0, 0], [0, 0], [0, 0], [0, 3]],
        [[[[1, 1, 1, 1], [1, 1, 1, 1]], [[1, 1, 1, 1], [1, 1, 1, 0]]]],
        [4.0, 4.0, 4.0, 4.0],
    )
    return planner, residual


def test_each_measure_is_a_row_with_the_policies_side_by_side(two_policies):
    loaded = [planner_comparison.load_policy_folder(f) for f in two_policies]
    columns = [planner_comparison.measures(p, held=1.0) for p in loaded]
    lines = planner_comparison.markdown(loaded, columns).splitlines()
    assert lines[0] == "| measure | highly_structured (4 seeds) | residual (4 seeds) |"
    cells = [[c.strip() for c in line.strip("|").split("|")] for line in lines[2:]]
    rows = {name: values for name, *values in cells}
    # 4.5 m/s within 10 %: seeds 0, 1, 3 of the planner (seed 2 fell), every residual seed
    assert rows["reaches 4.5 m/s"][0].startswith("75% [")
    assert rows["reaches 4.5 m/s"][1] == "100% [100%–100%]"
    assert rows["reaches 5 m/s"][1].startswith("75% [")  # all in the band, but seed 3 fell
    assert rows["median speed at v_d = 5 m/s"] == ["3.45", "4.75"]
    # the 1 s pulls: 60 N 3 of 4 and 100 N 1 of 4 seeds; the 0.5 s column is not read
    assert rows["survives 60 N backward, 1 s"][0].startswith("75% [")
    assert rows["survives 100 N backward, 1 s"][0].startswith("25% [")
    assert rows["COT, per-seed IQM"][1] == "4 [4–4]"
    # a seed that never reached 700 counts at the budget: IQM of 3e4, 4e4 (the middle half)
    rise = planner_comparison.measures(loaded[0], 1.0)[1]
    assert rise[0] == "env steps to 700, per-seed IQM" and rise[1][0] == pytest.approx(35_000)
    np.testing.assert_allclose(
        planner_comparison.measures(loaded[1], 1.0)[0][1][0], np.mean([870, 880])
    )


def test_missing_inputs_and_unmatched_studies_are_one_sentence(two_policies, tmp_path, capsys):
    planner, residual = two_policies
    (tmp_path / "residual" / "trot" / "push_sweep.json").unlink()
    err = one_sentence_exit(capsys, planner_comparison.main, [planner, residual])
    assert "push_sweep.json is missing: run benchmarks/push_sweep.py --study" in err
    err = one_sentence_exit(capsys, planner_comparison.main, [planner, "--held", "0.25"])
    assert "the push sweep held no push 0.25 s" in err
    gaits = tmp_path / "highly_structured" / "gaits.json"
    gaits.write_text(gaits.read_text().replace("[4.5, 5.0]", "[4.5, 5.5]"))
    (tmp_path / "other").mkdir()
    err = one_sentence_exit(capsys, planner_comparison.main, [planner, str(gaits)])
    assert "is a file, not a folder" in err
