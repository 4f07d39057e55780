"""Where the compilation cache goes: the CLI's default folder, the benchmarks' none, and an
empty `JAX_COMPILATION_CACHE_DIR` as no cache at all (JAX alone would still write XLA's
autotuning cache into the working directory)."""

import os
import subprocess
import sys
from pathlib import Path

import jax
import pytest
from helpers import one_sentence_exit, unusable_cache_folder

from mjx_quad.run.compilation_cache import (
    compilation_cache_dir,
    follow_environment,
    use_compilation_cache,
)

BENCHMARKS = Path(__file__).resolve().parent.parent / "benchmarks"


pytestmark = pytest.mark.usefixtures("keep_compilation_cache")


def test_the_cli_cache_defaults_to_the_user_cache_folder():
    assert compilation_cache_dir({"XDG_CACHE_HOME": "/c"}) == ("/c/mjx_quad/jax", False)
    home = str(Path("~/.cache/mjx_quad/jax").expanduser())
    assert compilation_cache_dir({}) == (home, False)
    assert compilation_cache_dir({"JAX_COMPILATION_CACHE_DIR": "/x"}) == ("/x", True)
    assert compilation_cache_dir({"JAX_COMPILATION_CACHE_DIR": ""}) == ("", True)  # off


def test_a_benchmark_leaves_the_cache_alone_when_the_variable_is_unset(monkeypatch):
    monkeypatch.delenv("JAX_COMPILATION_CACHE_DIR")
    jax.config.update("jax_compilation_cache_dir", "/set/by/the/caller")
    assert follow_environment() == "/set/by/the/caller"


def test_without_the_default_folder_there_is_no_cache_unless_one_is_named(tmp_path):
    assert compilation_cache_dir({}, use_default_folder=False) == ("", False)
    assert use_compilation_cache({}, use_default_folder=False) is None
    assert jax.config.jax_compilation_cache_dir is None
    named = str(tmp_path / "cache")
    assert (
        use_compilation_cache({"JAX_COMPILATION_CACHE_DIR": named}, use_default_folder=False)
        == named
    )
    assert jax.config.jax_compilation_cache_dir == named and Path(named).is_dir()


def test_an_empty_variable_turns_the_whole_cache_off():
    # None, not "": JAX takes "" for a cache that is on where it places XLA's autotuning cache
    for use_default_folder in (True, False):
        jax.config.update("jax_compilation_cache_dir", "/somewhere")
        assert use_compilation_cache({"JAX_COMPILATION_CACHE_DIR": ""}, use_default_folder) is None
        assert jax.config.jax_compilation_cache_dir is None


def test_a_benchmark_given_an_unusable_cache_folder_exits_with_one_sentence(
    tmp_path, monkeypatch, capsys
):
    monkeypatch.setenv("JAX_COMPILATION_CACHE_DIR", unusable_cache_folder(tmp_path))
    message = one_sentence_exit(capsys, follow_environment)
    assert message.startswith("error: JAX_COMPILATION_CACHE_DIR=")
    assert "cannot be used as a compilation cache" in message and message.endswith(".\n")


@pytest.mark.slow
@pytest.mark.parametrize("script", ["trot_stability.py", "train_throughput.py"])
def test_nothing_compiles_before_a_benchmark_has_checked_its_cache_folder(tmp_path, script):
    # a jitted op at import time would meet the bad folder first and print JAX's own warning;
    # train_throughput imports the agents, trainer, rollout and sharding modules too
    env = os.environ | {"JAX_COMPILATION_CACHE_DIR": unusable_cache_folder(tmp_path)}
    done = subprocess.run(
        [sys.executable, str(BENCHMARKS / script)],
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )
    lines = done.stderr.strip().splitlines()
    assert done.returncode == 2
    assert "cannot be used as a compilation cache" in lines[-1]
    assert not any("compilation cache entry" in line for line in lines)
