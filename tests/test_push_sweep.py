"""The push sweep: recovery times and statistics of hand-made runs with known answers, the case
grid's forces and order, the command line's files and bad input, and the hand-set trot under a
small and a huge push."""

import dataclasses
import json

import jax.numpy as jnp
import numpy as np
import pytest
from helpers import one_sentence_exit

from mjx_quad.analysis import push_recovery
from mjx_quad.analysis.study import push_study
from mjx_quad.analysis.study.pipeline import load_actors, save_actors
from mjx_quad.learn.config import TrainConfig
from mjx_quad.sim.controllers import planner
from mjx_quad.sim.env import EnvConfig, QuadrupedEnv

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
DT = 0.01
STEPS = 300  # 3 s; the push of `hand_made_recovery` ends at 1.5 s


def hand_made_recovery(speeds: np.ndarray, smoothing: float = 0.0) -> np.ndarray:
    return push_recovery.recovery_times(speeds, np.array(1.5), DT, 2.0, 0.1, smoothing)


def test_recovery_time_is_the_first_time_after_the_push_from_which_the_speed_stays_in_band():
    runs = np.full((6, STEPS), 2.0)
    runs[1, :200] = 0.0  # back to v_d from step 200 (t = 2.01 s)
    runs[2, 250] = 1.7  # 15 % slow at t = 2.51 s, in band from 2.52 s
    runs[3] = 1.85  # 7.5 % slow all along: in band
    runs[4] = 1.79  # 10.5 % slow all along: never
    runs[5, -1] = 0.0  # leaves the band at the last step: never
    np.testing.assert_allclose(hand_made_recovery(runs), [0.0, 0.51, 1.02, 0.0, np.inf, np.inf])


def test_recovery_time_uses_the_trailing_mean_speed():
    speed = np.full(STEPS, 2.0)
    speed[:200] = 0.5
    # 0.1 s = 10 steps: the mean is (9 x 2 + 0.5) / 10 = 1.85 (in band) once 9 steps are at v_d
    assert hand_made_recovery(speed, smoothing=0.1) == pytest.approx(2.09 - 1.5)
    # +-25 %, a 0.25 s period, at its peak at the last step
    ripple = 2.0 + 0.5 * np.cos(2 * np.pi * (np.arange(STEPS) - STEPS + 1) / 25)
    assert hand_made_recovery(ripple) == np.inf
    assert hand_made_recovery(ripple, smoothing=0.25) == 0.0


def test_a_fall_or_a_non_finite_step_is_not_survived_and_never_recovered():
    config = push_recovery.PushSweepConfig(magnitudes=(10.0,), durations=(0.5,), seconds=6.0)
    zeros = np.zeros((2, 3, 600))
    runs = {"forward_velocity": zeros + 3.0, "fallen": zeros.copy(), "nonfinite": zeros.copy()}
    runs["fallen"][0, 1, 10] = 1.0  # seed 0, forward push: one fallen step
    runs["nonfinite"][1, 2, -1] = 1.0  # seed 1, backward push: the last step non-finite
    out = push_recovery.outcomes(runs | {"control_dt": DT}, config)
    np.testing.assert_array_equal(out["survived"], [[True, False, True], [True, True, False]])
    np.testing.assert_array_equal(out["recovery_time"], [[0, np.inf, 0], [0, 0, np.inf]])


def test_statistics_of_a_hand_made_case():
    survived = np.array([[1, 1], [1, 1], [0, 1], [1, 1]], bool)
    recovery = np.array([[0.5, 0.5], [1.0, 0.5], [np.inf, 0.5], [2.0, 0.5]])
    stats = push_recovery.statistics(survived, recovery, horizon=np.array([5.0, 5.0]))
    rate, low, high = stats["survival"][0]
    assert rate == 0.75 and 0.0 <= low < 0.75 < high <= 1.0
    iqm, low, high = stats["recovery_time"][0]  # [0.5, 1, 2, 5 (never, at the horizon)]
    assert iqm == pytest.approx(1.5) and 0.5 <= low < 1.5 < high <= 5.0
    np.testing.assert_array_equal(stats["never_recovered"], [1, 0])
    np.testing.assert_array_equal(stats["survival"][1], [1.0, 1.0, 1.0])
    np.testing.assert_array_equal(stats["recovery_time"][1], [0.5, 0.5, 0.5])


SMALL = push_recovery.PushSweepConfig(
    magnitudes=(10.0, 1000.0), durations=(0.1, 1.0), push_start=1.5, seconds=3.0
)


def test_case_forces_push_each_case_at_its_time_in_its_direction():
    env = QuadrupedEnv(EnvConfig(policy="highly_structured"))
    forces = push_recovery.case_forces(env, SMALL)
    cases = SMALL.cases()
    assert forces.force.shape[0] == 1 + len(cases)
    for t in (1.49, 1.55, 2.45, 2.5):
        active = np.asarray(forces.start <= t) & np.asarray(t < forces.start + forces.duration)
        x = np.asarray(jnp.einsum("cm,cm,cm->c", active, forces.body_mask[:, :, env.torso_id],
                                  forces.force[:, :, 0]))  # fmt: skip
        sign = {"forward": 1.0, "backward": -1.0}
        expected = [0.0] + [sign[a] * m * (t < 1.5 + d) * (t >= 1.5) for a, d, m in cases]
        np.testing.assert_allclose(x, expected)


def test_the_summary_puts_each_case_in_its_grid_cell():
    config = SMALL
    runs = synthetic_runs(config, seeds=3)
    index = 1 + config.cases().index(("backward", 1.0, 10.0))
    runs["fallen"][2, index, 5] = 1.0
    summary = push_recovery.summarize(runs, config)
    survived = summary["cases"]["survived_per_seed"]
    assert survived.shape == (2, 2, 2, 3)
    assert not survived[1, 1, 0, 2] and survived.sum() == survived.size - 1
    assert summary["cases"]["never_recovered"][1, 1, 0] == 1
    assert summary["horizon"][0, 1, 0] == pytest.approx(3.0 - 2.5)


def synthetic_runs(config: push_recovery.PushSweepConfig, seeds: int) -> dict:
    """Runs at v_d everywhere: every seed survives and recovers at once."""
    shape = (seeds, 1 + len(config.cases()), round(config.seconds / DT))
    zeros = np.zeros(shape, np.float32)
    return {
        "forward_velocity": zeros + config.velocity,
        "fallen": zeros.copy(),
        "nonfinite": zeros.copy(),
        "control_dt": DT,
    }


@pytest.mark.parametrize(
    "change",
    [{"magnitudes": (0.0, 10.0)}, {"magnitudes": (2000.0,)}, {"durations": (6.0,)}],
)
def test_config_problems_are_one_sentence(change):
    problem = dataclasses.replace(push_recovery.PushSweepConfig(), **change).problem()
    assert problem is not None and problem.count(". ") == 0
    assert push_recovery.PushSweepConfig().problem() is None


@pytest.fixture
def study(tmp_path):
    """A study folder: results.json with one highly structured policy, best_actors.npz."""
    cfg = TrainConfig(policy="highly_structured")
    result = {"policy": cfg.policy, "config": dataclasses.asdict(cfg), "runs": {"early_stop": {}}}
    (tmp_path / "results.json").write_text(json.dumps({"policies": {cfg.policy: result}}))
    actor = {"params": {"linear": {"kernel": np.zeros((2, 1, 16)), "bias": np.ones((2, 16))}}}
    save_actors({cfg.policy: {"early_stop": actor}}, tmp_path / "best_actors.npz")
    return tmp_path


def test_actors_come_back_from_the_study_file(study):
    actors = load_actors(study / "best_actors.npz")["highly_structured"]["early_stop"]
    np.testing.assert_array_equal(actors["params"]["linear"]["bias"], np.ones((2, 16)))
    assert actors["params"]["linear"]["kernel"].shape == (2, 1, 16)


def test_the_command_line_writes_json_figure_and_table(study, monkeypatch, capsys):
    def fake_sweep(env_config, policy, params, config):
        assert env_config.policy == "highly_structured" and params["params"]["linear"]
        runs = synthetic_runs(config, seeds=2)
        runs["fallen"][1, -1, 3] = 1.0  # seed 1 falls under the last case
        return runs

    monkeypatch.setattr(push_recovery, "run_sweep", fake_sweep)
    push_study.main(["--study", str(study), "--magnitudes", "10,1000", "--durations", "0.1,1"])
    lines = capsys.readouterr().out.strip().splitlines()
    # 1000 N: seed 0 recovers at once, seed 1 never (counted at 10 - 5 s): IQM 2.5, a lower bound
    assert lines[-1] == "| highly_structured | backward | 1 | 2/2 0.00 | 1/2 ≥2.50 (1 never) |"
    record = json.loads((study / "push_sweep.json").read_text())
    cases = record["policies"]["highly_structured"]["summary"]["cases"]
    assert cases["recovery_time_per_seed"][1][1][1] == [0.0, None]  # null: never recovered
    assert (study / "push_sweep.png").read_bytes()[:8] == PNG_MAGIC
    assert "highly_structured (early_stop seeds" in "\n".join(lines)
    assert "2/2 survive; in band (v_d 3 m/s ± 10%) to the end from 4 s + [0.00, 0.00] s" in (
        "\n".join(lines)
    )


def test_bad_input_is_one_sentence(study, tmp_path, capsys):
    missing = ["--study", str(tmp_path / "missing")]
    assert "is not a folder" in one_sentence_exit(capsys, push_study.main, missing)
    out_of_range = ["--study", str(study), "--magnitudes", "10,5000"]
    assert "magnitudes must be in (0, 1000] N" in one_sentence_exit(
        capsys, push_study.main, out_of_range
    )
    (study / "best_actors.npz").write_bytes(b"not a zip")
    assert "not a readable .npz" in one_sentence_exit(
        capsys, push_study.main, ["--study", str(study)]
    )
    save_actors({"direct": {"early_stop": {"w": np.zeros((2, 3))}}}, study / "best_actors.npz")
    no_actors = one_sentence_exit(capsys, push_study.main, ["--study", str(study)])
    assert "holds no actors of highly_structured" in no_actors
    (study / "results.json").write_text(json.dumps({"policies": {"direct": {}}}))
    no_config = one_sentence_exit(capsys, push_study.main, ["--study", str(study)])
    assert "a policy without its config" in no_config
    (study / "best_actors.npz").unlink()
    assert "saved no actors" in one_sentence_exit(capsys, push_study.main, ["--study", str(study)])


@pytest.mark.slow
def test_the_hand_set_trot_survives_a_small_push_and_falls_under_a_huge_one():
    """Both directions at 3 m/s, pushes at 1.5 s on the torso: 10 N held 0.1 s or 1 s is
    survived, 1000 N held 1 s is not (nor held 0.1 s)."""
    trot = lambda params, actor_input: planner.reference_action()  # noqa: E731
    runs = push_recovery.run_sweep(EnvConfig(), trot, {"unused": jnp.zeros((1, 1))}, SMALL)
    summary = push_recovery.summarize(runs, SMALL)
    survived = summary["cases"]["survived_per_seed"][..., 0]  # (directions, durations, magnitudes)
    assert summary["baseline"]["survived"].all()
    np.testing.assert_array_equal(survived[:, :, 0], True)
    np.testing.assert_array_equal(survived[:, :, 1], False)
    np.testing.assert_array_equal(summary["cases"]["recovery_time_per_seed"][:, :, 1], np.inf)
