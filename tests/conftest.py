"""Shared, compiled-once fixtures: one tiny command-line run per policy.

Compiled programs are also kept in a persistent JAX cache for the session (subprocesses inherit
it through the environment), so a test that runs the fixture's exact CLI config again, in this
process or another, loads the executable instead of compiling it for another minute. XLA's
CPU backend compiles at its lowest optimization level (also inherited).
"""

import os
import sys
import tempfile
from pathlib import Path

os.environ.setdefault("JAX_COMPILATION_CACHE_DIR", tempfile.mkdtemp(prefix="mjx_quad_jax_cache_"))
os.environ.setdefault("JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS", "1")
# The suite's time is mostly XLA compiling tiny programs: LLVM's cheapest optimization level
# compiles about 20 % faster here, and the programs it makes run just as correctly.
if "xla_backend_optimization_level" not in os.environ.get("XLA_FLAGS", ""):
    os.environ["XLA_FLAGS"] = (
        os.environ.get("XLA_FLAGS", "") + " --xla_backend_optimization_level=0"
    ).strip()

# Tests import the benchmark scripts (`from benchmarks import rise_steps`): the repository root.
REPO_ROOT = str(Path(__file__).resolve().parent.parent)
if REPO_ROOT not in sys.path:
    sys.path.insert(0, REPO_ROOT)

import jax  # noqa: E402
import pytest  # noqa: E402

from mjx_quad.train import main  # noqa: E402

jax.config.update("jax_compilation_cache_dir", os.environ["JAX_COMPILATION_CACHE_DIR"])
jax.config.update(
    "jax_persistent_cache_min_compile_time_secs",
    float(os.environ["JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS"]),
)

TINY_RUN = [
    "task.episode_steps=20",
    "total_steps=240",
    "eval_every=40",
    "num_envs=2",
    "eval_episodes=2",
    "random_steps=20",
    "buffer_size=200",
    "seeds=2",
    "agent.batch_size=8",
    "agent.actor_hidden=[16]",
    "agent.critic_hidden=[16]",
    "agent.ddpg_updates=2",
    "progress=false",
]
POLICIES = ("direct", "structured", "highly_structured")


@pytest.fixture(scope="session")
def cli_runs(tmp_path_factory):
    """policy -> run folder of a finished tiny CLI run (6 chunks, 2 seeds)."""
    root = tmp_path_factory.mktemp("cli_runs")
    runs = {}
    for policy in POLICIES:
        run_dir = root / policy
        assert main([f"policy={policy}", f"out_dir={run_dir}", *TINY_RUN]) == 0
        runs[policy] = run_dir
    return runs
