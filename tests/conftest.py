"""The suite's set-up, before any test module imports JAX: a persistent compilation cache for the
session and XLA's CPU backend at its lowest optimization level. Both go into the environment
before pytest-xdist starts its workers, so they and every subprocess share them: a test that runs
a fixture's exact CLI config again, in this process or another, loads the executable instead of
compiling it for another minute.

The fixtures and hooks live in plugins named below: `command_line_runs` (tiny command-line runs
and the executed notebook, made once per session) and `xdist_groups` (which worker runs what);
`helpers` holds the functions tests import.
"""

import os
import tempfile

os.environ.setdefault("JAX_COMPILATION_CACHE_DIR", tempfile.mkdtemp(prefix="mjx_quad_jax_cache_"))
os.environ.setdefault("JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS", "1")
# The suite's time is mostly tracing and XLA compiling tiny programs. LLVM's cheapest
# optimization level compiles about 20 % faster here, and the programs it makes run just as
# correctly. Skipping the HLO verifier (XLA's check of its own passes) and compiling each program
# as one LLVM module (not split for threads that the other worker keeps busy anyway) take another
# 10-15 % off; those two leave the executables the same, bit for bit. XLA's older fusion codegen
# (the CPU fusion emitters off) compiles a tiny TD3 chunk in 7-10 s instead of 13-15 s; its
# results differ from the default's in the last bits, so the suite compares its runs only with
# each other (a subprocess inherits these flags). A flag the caller set stands.
XLA_TEST_FLAGS = {
    "xla_backend_optimization_level": "0",
    "xla_disable_hlo_passes": "hlo-verifier",
    "xla_cpu_parallel_codegen_split_count": "1",
    "xla_cpu_use_fusion_emitters": "false",
}
for name, value in XLA_TEST_FLAGS.items():
    if name not in os.environ.get("XLA_FLAGS", ""):
        os.environ["XLA_FLAGS"] = f"{os.environ.get('XLA_FLAGS', '')} --{name}={value}".strip()

import jax  # noqa: E402
import pytest  # noqa: E402

from mjx_quad.run.compilation_cache import use_compilation_cache  # noqa: E402
from mjx_quad.run.garbage_collection import collect_less_often  # noqa: E402

collect_less_often()  # a quarter of each trace's time otherwise

use_compilation_cache(os.environ)  # the folder set above, or none where the caller set it empty
jax.config.update(
    "jax_persistent_cache_min_compile_time_secs",
    float(os.environ["JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS"]),
)

pytest_plugins = ("command_line_runs", "xdist_groups")


@pytest.fixture
def keep_compilation_cache():
    """Put JAX's cache setting back as the test found it (tests that change it use this)."""
    before = jax.config.jax_compilation_cache_dir
    yield
    jax.config.update("jax_compilation_cache_dir", before)
