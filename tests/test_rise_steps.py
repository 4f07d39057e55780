"""Table II bookkeeping of `mjx_quad.analysis.study` on synthetic curves (no training)."""

import json
import threading

import numpy as np
import pytest
from helpers import one_sentence_exit


@pytest.fixture(scope="module")
def rise_steps():
    from mjx_quad.analysis import study as rise_steps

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


def test_the_table_says_whether_every_chunk_ran(rise_steps):
    """Four points of 5000 steps make a complete 2e4-step run; a run cut after three chunks
    says so."""
    result = synthetic_result(rise_steps)
    results = {"meta": META, "policies": {"highly_structured": {"meta": META, **result}}}
    assert "complete" in rise_steps.markdown(results).splitlines()[0]
    results["policies"]["highly_structured"]["chunk_end_s"] = result["chunk_end_s"][:3]
    assert "cut off after 3 of 4 chunks" in rise_steps.markdown(results).splitlines()[0]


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


def test_a_learning_setting_other_than_the_papers_is_named_in_the_table(rise_steps):
    result = synthetic_result(rise_steps)
    paper = rise_steps.markdown({"meta": META, "policies": {"structured": result}})
    assert "1 envs per run, physics" in paper
    meta = META | {"updates_per_step": 0.05, "batch_size": 2000}
    ours = rise_steps.markdown({"meta": meta, "policies": {"structured": result}})
    assert "1 envs per run, 0.05 updates per env step, minibatch 2000, physics" in ours


def test_a_solver_setting_other_than_the_default_is_named_in_the_table(rise_steps):
    result = synthetic_result(rise_steps)
    result["config"]["physics"] = {"physics_dt": 0.005, "substeps": 2, "ls_iterations": 8}
    default = rise_steps.markdown({"meta": META, "policies": {"structured": result}})
    assert "physics 0.005 s x 2; complete." in default
    result["config"]["physics"] |= {
        "ls_iterations": 2,
        "implicit_damping": True,
        "xml_path": "a.xml",
    }
    ours = rise_steps.markdown({"meta": META, "policies": {"structured": result}})
    named = "physics 0.005 s x 2, 2 line-search iterations, implicit damping, robot XML a.xml;"
    assert named in ours


def test_bad_flags_fail_with_one_sentence(rise_steps, capsys):
    args = rise_steps.parse_args(["--policies", "walk", "--seeds", "1"])
    err = one_sentence_exit(capsys, rise_steps.check_args, args)
    assert err.startswith("error: unknown policy 'walk'")


def test_no_flags_give_the_protocol_of_table_two(rise_steps):
    """Each policy's envs per run by its algorithm (TD3 at the paper's one, one-step DDPG 10),
    networks at TF32, both cost functions, 10 seeds x 3e5 steps on a GPU."""
    from mjx_quad.analysis.study import protocol

    args = rise_steps.parse_args([])
    rise_steps.check_args(args)
    assert args.policies.split(",") == list(protocol.PAPER_POLICIES)
    assert args.matmul_precision == "tensorfloat32" and args.cost_functions == "both"
    assert protocol.GPU_DEFAULTS == {"seeds": 10, "total_steps": 300_000}
    envs = {p: protocol.train_config(args, p).num_envs for p in protocol.PAPER_POLICIES}
    assert envs == {"direct": 1, "structured": 1, "highly_structured": 10}
    given = rise_steps.parse_args(["--num-envs", "20"])
    assert {protocol.train_config(given, p).num_envs for p in protocol.PAPER_POLICIES} == {20}


def test_help_gives_every_default(rise_steps):
    """Each flag that takes a value names its default in --help; seeds and steps by backend."""
    from mjx_quad.analysis.study import protocol

    parser = protocol.parser()
    text = " ".join(parser.format_help().split())
    assert "seeds per policy and cost function (default: 10 on a GPU, 2 on the CPU)" in text
    for action in parser._actions:
        if action.nargs != 0 and action.default not in (None, ""):
            assert action.help and "default" in parser._get_formatter()._expand_help(action), (
                action.option_strings
            )


def test_an_update_ratio_that_would_be_rounded_is_refused(rise_steps, capsys):
    args = ["--num-envs", "20", "--updates-per-step", "0.07", "--eval-every", "1000"]
    with pytest.raises(SystemExit) as exit_info:
        rise_steps.check_args(rise_steps.parse_args(args))
    assert exit_info.value.code == 2
    err = capsys.readouterr().err
    assert "--updates-per-step x --num-envs must be a whole number" in err and "= 1.4" in err
    rise_steps.check_args(rise_steps.parse_args([*args[:3], "0.05", *args[4:]]))  # 1 per step


@pytest.mark.parametrize("flag", ["--seeds", "--total-steps"])
def test_an_explicit_zero_is_an_error_not_the_default(rise_steps, capsys, flag):
    one_sentence_exit(capsys, rise_steps.check_args, rise_steps.parse_args([flag, "0"]))


@pytest.mark.parametrize("overlap", [False, True])
def test_overlap_compiles_the_next_policy_while_the_current_one_trains(rise_steps, overlap):
    started = {policy: threading.Event() for policy in "abc"}

    def compile_one(policy):
        started[policy].set()
        return policy.upper()

    seen = []
    for compiled, waited in rise_steps.compiled_in_turn("abc", compile_one, overlap):
        seen.append(compiled)
        following = chr(ord(compiled.lower()) + 1)
        if following in started:  # "training" this one: has the next one begun compiling?
            assert started[following].wait(timeout=10 if overlap else 0.2) is overlap
        assert waited >= 0
    assert seen == ["A", "B", "C"]


def test_a_failed_background_compile_reaches_the_caller(rise_steps):
    def compile_one(policy):
        if policy == "b":
            raise ValueError("b does not compile")
        return policy

    programs = rise_steps.compiled_in_turn("ab", compile_one, overlap=True)
    assert next(programs)[0] == "a"
    with pytest.raises(ValueError, match="b does not compile"):
        next(programs)


def test_the_final_saturation_per_output_is_the_median_over_seeds(rise_steps):
    result = synthetic_result(rise_steps)
    assert result["table"]["early_stop"]["final_saturation_per_output_median"] is None
    result["action_names"] = ["k_r", "delta"]
    # seeds x evaluations x outputs: the last evaluation's seeds give k_r 0.2, 0.6, delta 1, 0
    per_output = [[[0.0, 0.0]] * 3 + [[0.2, 1.0]], [[0.0, 0.0]] * 3 + [[0.6, 0.0]]]
    result["runs"]["early_stop"]["eval_saturation_per_output"] = per_output
    table = rise_steps.curve_table(result, "early_stop")
    assert table["final_saturation_per_output_median"] == pytest.approx({"k_r": 0.4, "delta": 0.5})
