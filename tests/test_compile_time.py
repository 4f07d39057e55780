"""benchmarks/compile_time.py: its flags (timing itself is a benchmark, not a test)."""

import pytest
from helpers import one_sentence_exit


@pytest.fixture(scope="module")
def compile_time():
    from mjx_quad.analysis import compile_timing as compile_time

    return compile_time


def test_takes_rise_steps_flags_and_its_own(compile_time):
    args = compile_time.parse_args(["--policies", "direct", "--seeds", "1", "--chunks", "3"])
    assert args.policies == "direct" and args.seeds == 1 and args.chunks == 3
    assert args.out == "results/compile_time.json"  # its own --out: a JSON file, not a folder


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--chunks", "0"], "--chunks must be at least 1"),
        (["--replot", "results.json"], "--replot belongs to rise_steps.py"),
        (["--policies", "walk"], "unknown policy 'walk'"),
    ],
)
def test_bad_flags_fail_with_one_sentence(compile_time, capsys, argv, message):
    err = one_sentence_exit(capsys, compile_time.parse_args, ["--seeds", "1", *argv])
    assert err.startswith(f"error: {message}")
