"""benchmarks/throughput.py: comma-list flags that end in one sentence, and a tiny run of every
policy beside raw MJX and native MuJoCo, so that a GPU call finds it working."""

import json
import subprocess
import sys

import pytest
from command_line_runs import REPO_ROOT, subprocess_env
from helpers import one_sentence_exit

from mjx_quad.run.measuring import comma_list


def test_comma_list_reads_positive_integers_and_known_names():
    assert comma_list("--batch-sizes", "1, 16,256") == [1, 16, 256]
    assert comma_list("--policies", "direct,structured", ("direct", "structured")) == [
        "direct",
        "structured",
    ]


@pytest.mark.parametrize(
    "text, choices, message",
    [
        ("1,x", None, "error: --flag '1,x': write a comma list of positive integers."),
        ("1,,4", None, "error: --flag '1,,4': write a comma list of positive integers."),
        ("0", None, "error: --flag '0': write a comma list of positive integers."),
        ("-3", None, "error: --flag '-3': write a comma list of positive integers."),
        ("", None, "error: --flag '': write a comma list of positive integers."),
        ("a,", ("a", "b"), "error: --flag: unknown ''; choose from a, b."),
        ("c", ("a", "b"), "error: --flag: unknown 'c'; choose from a, b."),
    ],
)
def test_comma_list_refuses_in_one_sentence(capsys, text, choices, message):
    assert one_sentence_exit(capsys, comma_list, "--flag", text, choices) == message + "\n"


def _throughput(*argv: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "benchmarks/throughput.py", *argv],
        cwd=REPO_ROOT,
        env=subprocess_env(),
        capture_output=True,
        text=True,
    )


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--batch-sizes", "1,x"], "error: --batch-sizes '1,x': write a comma list"),
        (["--policies", ","], "error: --policies: unknown ''"),  # once a silent direct-only run
        (["--native-max-batch", "0"], "error: --repeats, --steps and --native-max-batch must"),
    ],
)
def test_throughput_bad_flags_are_one_sentence(tmp_path, argv, message):
    run = _throughput(*argv, "--out", str(tmp_path / "t.json"))
    assert run.returncode == 2, run.stderr
    assert run.stderr.strip().splitlines()[-1].startswith(message)
    assert not (tmp_path / "t.json").exists()


@pytest.mark.slow
def test_throughput_times_every_policy_beside_raw_mjx_and_native(tmp_path):
    out = tmp_path / "t.json"
    policies = "direct,structured,highly_structured,residual"
    run = _throughput(
        *("--batch-sizes", "2", "--steps", "3", "--repeats", "1", "--policies", policies),
        *("--native-max-batch", "2", "--physics-impl", "jax", "--out", str(out)),
    )
    assert run.returncode == 0, run.stderr[-2000:]
    (batch,) = json.loads(out.read_text())["batches"]
    assert batch["batch"] == 2
    records = [batch["raw_mjx"], *batch["env"].values(), batch["native_all_cores"]]
    assert len(records) == 6 and all(r["physics_steps_per_s"] > 0 for r in records), records
    assert all(batch["env"][p]["ratio_to_raw"] > 0 for p in policies.split(","))
    table = [line for line in run.stderr.splitlines() + run.stdout.splitlines() if "|" in line]
    assert table[-1].startswith("| 2 |")
