"""Where the compilation cache goes: the CLI's default folder, the benchmarks' none, and an
empty `JAX_COMPILATION_CACHE_DIR` as no cache at all (JAX alone would still write XLA's
autotuning cache into the working directory)."""

import os
import subprocess
import sys
from pathlib import Path

import jax
import pytest

from benchmarks import compile_cache
from mjx_quad.compilation_cache import compilation_cache_dir, use_compilation_cache


@pytest.fixture(autouse=True)
def _restore_suite_cache():
    yield
    jax.config.update("jax_compilation_cache_dir", os.environ["JAX_COMPILATION_CACHE_DIR"])


def test_the_cli_cache_defaults_to_the_user_cache_folder():
    assert compilation_cache_dir({"XDG_CACHE_HOME": "/c"}) == ("/c/mjx_quad/jax", False)
    home = str(Path("~/.cache/mjx_quad/jax").expanduser())
    assert compilation_cache_dir({}) == (home, False)
    assert compilation_cache_dir({"JAX_COMPILATION_CACHE_DIR": "/x"}) == ("/x", True)
    assert compilation_cache_dir({"JAX_COMPILATION_CACHE_DIR": ""}) == ("", True)  # off


def test_the_benchmarks_have_no_cache_unless_one_is_named(tmp_path):
    assert compilation_cache_dir({}, default=False) == ("", False)
    assert use_compilation_cache({}, default=False) is None
    assert jax.config.jax_compilation_cache_dir is None
    named = str(tmp_path / "cache")
    assert use_compilation_cache({"JAX_COMPILATION_CACHE_DIR": named}, default=False) == named
    assert jax.config.jax_compilation_cache_dir == named and Path(named).is_dir()


def test_an_empty_variable_turns_the_whole_cache_off():
    # None, not "": JAX takes "" for a cache that is on where it places XLA's autotuning cache
    for default in (True, False):
        jax.config.update("jax_compilation_cache_dir", "/somewhere")
        assert use_compilation_cache({"JAX_COMPILATION_CACHE_DIR": ""}, default) is None
        assert jax.config.jax_compilation_cache_dir is None


def test_a_benchmark_given_an_unusable_cache_folder_exits_with_one_sentence(tmp_path, monkeypatch):
    blocker = tmp_path / "file"
    blocker.write_text("")
    monkeypatch.setenv("JAX_COMPILATION_CACHE_DIR", str(blocker / "cache"))
    with pytest.raises(SystemExit) as stop:
        compile_cache.follow_environment()
    message = str(stop.value.code)
    assert message.startswith("error: JAX_COMPILATION_CACHE_DIR=")
    assert "cannot be used as a compilation cache" in message and "\n" not in message


def test_nothing_compiles_before_a_benchmark_has_checked_its_cache_folder(tmp_path):
    # a jitted op at import time would meet the bad folder first and print JAX's own warning
    blocker = tmp_path / "file"
    blocker.write_text("")
    script = Path(__file__).resolve().parent.parent / "benchmarks" / "trot_stability.py"
    env = os.environ | {"JAX_COMPILATION_CACHE_DIR": str(blocker / "cache")}
    done = subprocess.run(
        [sys.executable, str(script)], env=env, capture_output=True, text=True, timeout=300
    )
    ours = [line for line in done.stderr.splitlines() if "warp" not in line]  # mujoco's notice
    assert done.returncode != 0
    assert len(ours) == 1 and "cannot be used as a compilation cache" in ours[0]
