"""A path of the wrong kind (a file where a folder is expected, a folder where a file is, a path
inside a file) ends in one sentence naming it and exit code 2, before anything compiles."""

import subprocess
import sys

import pytest
from command_line_runs import REPO_ROOT, subprocess_env
from helpers import one_sentence_exit

from mjx_quad import train
from mjx_quad.analysis import evaluate, render, study
from mjx_quad.analysis.study import gait_study
from mjx_quad.errors import ConfigError
from mjx_quad.run.run_folder import load_policy

TINY = [
    "policy=highly_structured",
    "total_steps=40",
    "eval_every=40",
    "task.episode_steps=20",
    "num_envs=2",
    "eval_episodes=2",
    "random_steps=0",
    "seeds=1",
    "progress=false",
]


def exit_with(main, argv: list[str]) -> None:
    """Run a `main` that returns its exit code, exiting with it."""
    sys.exit(main(argv))


@pytest.fixture
def paths(tmp_path):
    """A plain file and an empty folder."""
    (tmp_path / "afile").write_text("not a folder\n")
    (tmp_path / "adir").mkdir()
    return tmp_path / "afile", tmp_path / "adir"


def test_train_paths(capsys, paths):
    file, folder = paths
    cases = [
        ([f"out_dir={file}"], f"out_dir '{file}' is a file, not a folder"),
        (
            [f"out_dir={file / 'run'}"],
            f"out_dir '{file / 'run'}' is inside '{file}', which is a file",
        ),
        (
            [f"physics.xml_path={folder}", f"out_dir={folder / 'run'}"],
            f"robot XML '{folder}' is a folder, not a file",
        ),
    ]
    for overrides, message in cases:
        err = one_sentence_exit(capsys, exit_with, train.main, [*TINY, *overrides])
        assert err == f"error: {message}.\n"
    assert not (folder / "run").exists()
    err = one_sentence_exit(capsys, exit_with, train.main, [f"resume={file}"])
    assert err == f"error: resume '{file}' is a file, not a run folder.\n"
    err = one_sentence_exit(capsys, exit_with, train.main, [f"resume={folder}"])
    assert "is not a run folder" in err


def test_evaluate_and_render_paths(capsys, paths):
    file, folder = paths
    expected = f"error: '{file}' is a file, not a run folder.\n"
    assert one_sentence_exit(capsys, exit_with, evaluate.main, [str(file)]) == expected
    assert one_sentence_exit(capsys, exit_with, render.main, [str(file)]) == expected
    (folder / "best_policy").mkdir()
    argv = [str(folder), "--out", str(file)]
    err = one_sentence_exit(capsys, exit_with, render.main, argv)
    assert err == f"error: --out '{file}' is a file, not a folder.\n"


def test_load_policy_of_a_file(paths):
    with pytest.raises(ConfigError, match="is a file, not a run folder"):
        load_policy(paths[0])


def test_study_paths(capsys, paths):
    file, folder = paths
    err = one_sentence_exit(capsys, study.main, ["--out", str(file)])
    assert err == f"error: --out '{file}' is a file, not a folder.\n"
    err = one_sentence_exit(capsys, study.main, ["--replot", str(folder), "--out", str(folder)])
    assert err == f"error: --replot '{folder}' is a folder, not a file.\n"
    err = one_sentence_exit(capsys, study.main, ["--xml-path", str(folder), "--out", str(folder)])
    assert err == f"error: --xml-path '{folder}' is a folder, not a file.\n"
    err = one_sentence_exit(capsys, gait_study.main, ["--out", str(file / "gaits")])
    assert err == f"error: --out '{file / 'gaits'}' is inside '{file}', which is a file.\n"


def test_benchmark_paths(paths):
    """The benchmark scripts themselves, run at once as subprocesses."""
    file, folder = paths
    cases = {
        ("push_sweep.py", "--study", str(file)): f"--study {file} is not a folder",
        ("push_sweep.py", "--study", str(folder), "--out", str(file)): (
            f"--out '{file}' is a file, not a folder"
        ),
        ("many_seeds.py", str(folder), "--out", str(file)): (
            f"--out '{file}' is a file, not a folder"
        ),
        # a benchmark's JSON --out is checked before it measures anything
        ("trot_stability.py", "--out", str(folder)): f"--out '{folder}' is a folder, not a file",
    }
    running = {
        case: subprocess.Popen(
            [sys.executable, f"benchmarks/{case[0]}", *case[1:]],
            cwd=REPO_ROOT,
            env=subprocess_env(),
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        for case in cases
    }
    for case, proc in running.items():
        _, err = proc.communicate(timeout=120)
        assert (proc.returncode, err) == (2, f"error: {cases[case]}.\n"), case
