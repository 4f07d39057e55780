"""benchmarks/train_throughput.py end to end at a CPU size, so that a GPU call finds it working."""

import json

import pytest
from helpers import one_sentence_exit


@pytest.fixture(scope="module")
def train_throughput():
    from mjx_quad.run import training_throughput as train_throughput

    return train_throughput


@pytest.mark.slow
def test_one_step_ddpg_width_is_timed_and_counted(train_throughput, tmp_path, capsys):
    out = tmp_path / "tt.json"
    train_throughput.main(
        [
            *("--algorithms", "ddpg", "--ddpg-seeds", "2", "--ddpg-envs", "3"),
            *("--chunk-steps", "10", "--episode-steps", "10", "--repeats", "1"),
            *("--random-steps", "0", "--skip-profile", "--out", str(out)),
        ]
    )
    (record,) = json.loads(out.read_text())["records"]
    assert record["finite"] and record["compile_s"] > 0 and record["median_s"] > 0
    assert record["kernels_per_iteration"] is None  # episodes loop an unknown number of times
    # a chunk holds a whole round (3 episodes of at most 10 steps): one round or more per run
    rounds = record["rounds_per_run_per_chunk"]
    assert rounds >= 1 and record["warmup_rounds_per_run"] >= 1
    assert 3 * rounds <= record["env_steps_per_chunk"] / 2 <= 30 * rounds
    updates_per_chunk = record["updates_per_s"] * record["median_s"]
    assert updates_per_chunk == pytest.approx(2 * 3 * rounds)  # 3 updates per round, 2 runs
    lines = capsys.readouterr().out.strip().splitlines()
    assert lines[-1].startswith("| ddpg | 2 | 3 |")
    assert lines[-1].split("|")[6].strip() == "1"  # the sweep's first width is its own baseline


def test_a_width_without_a_baseline_shows_no_ratio(train_throughput):
    record = {
        "algorithm": "td3",
        "seeds": 1024,
        "num_envs": 1,
        "env_steps_per_s": 3.2e4,
        "updates_per_s": 3.2e4,
        "compile_s": 60.0,
        "median_s": 4.5,
        "memory": {},
        "extrapolated_3e5_s": 7000.0,
        "buffer_bytes_per_run": 2.9e7,
    }
    results = {"environment": {"device": {"device_kind": "cpu"}}, "records": [record]}
    assert train_throughput.markdown_table(results).splitlines()[-1].split("|")[6].strip() == "—"
    record["speedup_vs_one_by_one"] = 73.0
    assert train_throughput.markdown_table(results).splitlines()[-1].split("|")[6].strip() == "73"


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--algorithms", "sac"], "--algorithms: unknown 'sac'; choose from td3, ddpg"),
        (["--seeds", "1,x"], "--seeds '1,x': write a comma list of positive integers"),
        (
            ["--td3-policy", "highly_structured"],
            "--td3-policy must be one of direct, structured, residual",
        ),
        (["--td3-envs", "4", "--updates-per-step", "0.1"], "--updates-per-step x --td3-envs must"),
        (
            ["--td3-envs", "20", "--updates-per-step", "0.05"],
            "--updates-per-step x --ddpg-envs must",  # the default sweep has DDPG widths 1, 10
        ),
    ],
)
def test_bad_flags_fail_with_one_sentence(train_throughput, capsys, argv, message):
    err = one_sentence_exit(capsys, train_throughput.main, argv)
    assert err.startswith(f"error: {message}") and err.endswith(".\n")


@pytest.mark.slow
def test_td3_profile_counts_the_update_traffic_without_the_buffer(train_throughput, tmp_path):
    out = tmp_path / "tt.json"
    train_throughput.main(
        [
            *("--algorithms", "td3", "--seeds", "2", "--td3-envs", "1"),
            *("--chunk-steps", "20", "--episode-steps", "10", "--repeats", "1"),
            *("--random-steps", "0", "--out", str(out)),
        ]
    )
    (record,) = json.loads(out.read_text())["records"]
    profile = record["profile"]
    # TD3's networks at the paper's sizes: two (46, 400, 300, 1) critics and a (26, 400, 300, 20)
    # actor, each with a target copy
    critic = 46 * 400 + 400 + 400 * 300 + 300 + 300 + 1
    actor = 26 * 400 + 400 + 400 * 300 + 300 + 300 * 20 + 20
    weights_bytes = 2 * 4 * (2 * critic + actor)  # float32, networks and targets, per run
    # an update reads every weight and Adam moment at least once, but not the whole buffer
    assert 2 * weights_bytes < profile["update_bytes"] < 2 * record["buffer_bytes_per_run"]
    assert profile["update_gbytes_per_s"] > 0
    # the chunk's loop of 20 iterations was found and its body counted
    assert isinstance(record["kernels_per_iteration"], int) and record["kernels_per_iteration"] > 0
