"""One config path: the study's and the benchmarks' training configs pass through the command
line's validation (`run.validation.validate`), so a value the command line refuses is refused
there too, in the same sentence and with exit code 2."""

import pytest
from helpers import one_sentence_exit

from mjx_quad.analysis.study import protocol
from mjx_quad.errors import ConfigError
from mjx_quad.run import reproducibility, training_throughput
from mjx_quad.run.cli_config import parse_overrides
from mjx_quad.run.validation import validate


def study_args(*flags: str):
    return protocol.parse_args(["--seeds", "1", "--total-steps", "20000", *flags])


def cli_sentence(overrides: list[str]) -> str:
    """What the command line says of these overrides."""
    with pytest.raises(ConfigError) as info:
        parse_overrides(overrides)
    return str(info.value)


@pytest.mark.parametrize("policy", protocol.POLICIES)
def test_the_studys_config_of_each_policy_passes_the_command_lines_validation(policy):
    cfg = protocol.train_config(study_args(), policy)
    assert validate(cfg) is cfg
    protocol.check_args(study_args("--policies", policy))  # no exit


@pytest.mark.parametrize(
    "flags, overrides",
    [
        # checks the study's own flags lacked before: each now says what the command line says
        (["--episode-steps", "0"], ["task.episode_steps=0"]),
        (
            ["--policies", "structured", "--num-envs", "7", "--eval-every", "7000"],
            ["policy=structured", "num_envs=7", "eval_every=7000"],
        ),
        (
            ["--policies", "direct", "--substeps", "2", "--implicit-damping"],
            ["policy=direct", "physics.substeps=2", "physics.implicit_damping=true"],
        ),
    ],
)
def test_a_bad_value_given_to_the_study_fails_with_the_command_lines_sentence(
    flags, overrides, capsys
):
    args = study_args(*flags)
    sentence = cli_sentence(overrides)
    assert one_sentence_exit(capsys, protocol.check_args, args).strip() == f"error: {sentence}."
    with pytest.raises(ConfigError) as info:  # what the compile-time, gait and SB3 scripts build
        protocol.train_config(args, args.policies.split(",")[0])
    assert str(info.value) == sentence


def test_the_studys_own_flag_sentences_come_first(capsys):
    """--num-envs must divide --eval-every for every policy in the study (the command line asks
    it of TD3 alone): its flag sentence stays the study's."""
    args = study_args("--num-envs", "3", "--eval-every", "5000")
    err = one_sentence_exit(capsys, protocol.check_args, args)
    assert err.startswith("error: --num-envs must be positive and divide --eval-every")


def test_the_throughput_benchmark_refuses_what_the_command_line_refuses(capsys, tmp_path):
    argv = ["--algorithms", "ddpg", "--ddpg-envs", "1,400", "--out", str(tmp_path / "t.json")]
    err = one_sentence_exit(capsys, training_throughput.main, argv)
    sentence = cli_sentence(["num_envs=400", "task.episode_steps=1000"])
    assert err.strip() == f"error: {sentence}." and not (tmp_path / "t.json").exists()


def test_the_reproducibility_check_refuses_what_the_command_line_refuses(capsys):
    args = reproducibility.parse_args(["--policy", "direct", "--num-envs", "7"])
    err = one_sentence_exit(capsys, reproducibility.train_config, args)
    sentence = cli_sentence(["policy=direct", "num_envs=7", "eval_every=5000", "total_steps=15000"])
    assert err.strip() == f"error: {sentence}."
