"""The many-seed comparison (`mjx_quad.analysis.study.seeds`) on study folders made by hand, whose
rise steps, rewards and so the claims' verdicts are known."""

import json
from pathlib import Path

import numpy as np
import pytest

from mjx_quad.analysis.study import seeds

GRID = 5000  # env steps between evaluations
BUDGET = 300_000


def write_study(folder: Path, policy: str, rises: list, best: list) -> Path:
    """A results.json whose seeds first reach 700 at `rises` and whose highest evaluation return
    is `best` (>= 700, reached at the run's end); a seed whose rise is None ends at 600."""
    steps = np.arange(GRID, BUDGET + 1, GRID, dtype=float)
    returns = []
    for rise, top in zip(rises, best, strict=True):
        curve = np.where(steps < (rise if rise is not None else np.inf), 100.0, 700.0)
        curve[-1] = top if rise is not None else 600.0
        returns.append(curve.tolist())
    result = {
        "config": {"total_steps": BUDGET},
        "chunk_end_s": (steps / 1e4).tolist(),
        "runs": {
            "early_stop": {"eval_steps": [steps.tolist()] * len(rises), "eval_returns": returns}
        },
        "meta": {"device": "hand-made"},
    }
    folder.mkdir(parents=True)
    (folder / "results.json").write_text(json.dumps({"meta": {}, "policies": {policy: result}}))
    return folder


@pytest.fixture
def paper_like(tmp_path: Path) -> list[Path]:
    """64 seeds each: structured takes exactly 3x the highly structured policy's steps and direct
    2x; rewards order structured > highly structured > direct with a clear gap."""
    rng = np.random.default_rng(0)
    fast = GRID * rng.integers(2, 12, 64)
    noise = rng.normal(0.0, 3.0, (3, 64))
    return [
        write_study(tmp_path / "hs", "highly_structured", list(fast), list(830 + noise[0])),
        write_study(tmp_path / "s", "structured", list(3 * fast), list(870 + noise[1])),
        write_study(tmp_path / "d", "direct", list(2 * fast), list(790 + noise[2])),
    ]


def test_rise_steps_and_rewards_come_back_per_seed(paper_like):
    found = seeds.load(paper_like)
    assert list(found) == ["direct", "structured", "highly_structured"]
    hs = found["highly_structured"]
    assert len(hs.rise_steps) == 64 and hs.never_reached == 0 and hs.budget == BUDGET
    assert hs.rise_steps == tuple(found["structured"].rise_steps[i] // 3 for i in range(64))
    assert np.mean(hs.highest_reward) == pytest.approx(830, abs=2)


def test_an_exact_third_holds_the_first_claim_and_a_half_fails_the_second(paper_like):
    claims = {c["slow"]: c for c in seeds.rise_claims(seeds.load(paper_like))}
    third = claims["structured"]
    assert third["ratio"] == pytest.approx(1 / 3) and third["low"] <= 1 / 3 <= third["high"]
    assert third["verdict"] == "holds" and third["bound"] == ""
    half = claims["direct"]
    assert half["ratio"] == pytest.approx(1 / 2)
    assert half["verdict"] == "more steps than claimed" and half["low"] > 1 / 4


def test_the_paper_reward_order_holds_where_the_gap_is_clear(paper_like):
    order = seeds.reward_order(seeds.load(paper_like))
    assert [(o["upper"], o["lower"], o["verdict"]) for o in order] == [
        ("structured", "highly_structured", "holds"),
        ("highly_structured", "direct", "holds"),
    ]
    assert order[0]["ratio"] == pytest.approx(870 / 830, rel=0.01)


def test_reversed_and_inseparable_orders(tmp_path):
    base = np.linspace(-1.0, 1.0, 32)
    folders = [
        write_study(tmp_path / "s", "structured", [GRID] * 32, list(800 + base)),
        write_study(tmp_path / "hs", "highly_structured", [GRID] * 32, list(850 + base)),
        write_study(tmp_path / "d", "direct", [GRID] * 32, list(850 + base[::-1])),
    ]
    verdicts = [o["verdict"] for o in seeds.reward_order(seeds.load(folders))]
    assert verdicts == ["reversed", "not separated"]


def test_seeds_that_never_rise_make_the_ratio_an_upper_bound(tmp_path):
    fast = [GRID * (1 + k % 16) for k in range(32)]  # 3x stays within the budget
    slow = [None if k % 4 == 0 else 3 * r for k, r in enumerate(fast)]
    folders = [
        write_study(tmp_path / "hs", "highly_structured", fast, [800.0] * 32),
        write_study(tmp_path / "s", "structured", slow, [800.0] * 32),
    ]
    found = seeds.load(folders)
    assert found["structured"].never_reached == 8
    (claim,) = seeds.rise_claims(found)
    assert claim["bound"] == "upper bound"
    counted = found["structured"].rise_for_statistics
    assert counted.max() == BUDGET and np.sum(counted == BUDGET) == 8


def test_profiles_count_the_seeds(tmp_path):
    rises = [GRID, 2 * GRID, 3 * GRID, None]
    folder = write_study(tmp_path / "hs", "highly_structured", rises, [700.0, 800.0, 900.0, 0.0])
    s = seeds.load([folder])["highly_structured"]
    share, low, high = seeds.rise_profile(s, np.array([0, GRID, 2.5 * GRID, BUDGET]))
    np.testing.assert_allclose(share, [0, 0.25, 0.5, 0.75])
    assert np.all(low <= share) and np.all(share <= high)
    share, _, _ = seeds.reward_profile(s, np.array([599.0, 650.0, 850.0]))
    np.testing.assert_allclose(share, [1.0, 0.75, 0.25])  # the never-risen seed's best is 600


def test_the_command_writes_its_table_json_and_figure(paper_like, tmp_path, capsys):
    out = tmp_path / "out"
    seeds.main([*map(str, paper_like), "--out", str(out)])
    printed = capsys.readouterr().out
    assert "| highly_structured / structured | about 1/3 (0.33) | 0.333" in printed
    assert (out / "seeds.md").read_text() in printed
    summary = json.loads((out / "seeds.json").read_text())
    assert len(summary["policies"]["direct"]["rise_steps"]) == 64
    assert (out / "seeds.png").stat().st_size > 10_000


@pytest.mark.parametrize(
    "case, sentence",
    [
        ("missing", "results.json not found"),
        ("twice", "policy highly_structured is in both"),
        ("cost", "has no no_early_stop runs of highly_structured"),
    ],
)
def test_bad_folders_end_in_one_sentence(tmp_path, capsys, case, sentence):
    folder = write_study(tmp_path / "hs", "highly_structured", [GRID], [800.0])
    folders = {"missing": [tmp_path / "nothing"], "twice": [folder, folder], "cost": [folder]}
    extra = ["--cost-function", "no_early_stop"] if case == "cost" else []
    with pytest.raises(SystemExit) as ended:
        seeds.main([*map(str, folders[case]), "--out", str(tmp_path / "out"), *extra])
    assert ended.value.code == 2
    err = capsys.readouterr().err.strip()
    assert sentence in err and err.count("\n") == 0
    assert not (tmp_path / "out").exists()
