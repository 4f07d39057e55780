"""benchmarks/env_step_parts.py: the kernels of one scan step, a tiny run whose
three programs agree with what they claim, and one sentence for a bad flag."""

import json
import subprocess
import sys

import jax
import jax.numpy as jnp
import pytest
from command_line_runs import REPO_ROOT, subprocess_env

from mjx_quad.run import step_parts as env_step_parts


def _scan_text(step) -> str:
    run = lambda x: jax.lax.scan(lambda c, _: (step(c), None), x, None, length=7)[0]  # noqa: E731
    return jax.jit(run).lower(jnp.ones(16)).compile().as_text()


def test_kernels_counts_one_step_of_the_scan_with_its_inner_loops_at_their_trips():
    plain = env_step_parts.kernels(_scan_text(lambda x: jnp.sin(x) * x), 7)
    assert 1 <= sum(plain.values()) < 7  # one step's kernels, not the scan's seven
    assert not set(plain) & env_step_parts._NOT_KERNELS

    def looped(x):  # an inner loop of 40 trips that XLA can neither unroll away nor fuse
        return jax.lax.fori_loop(0, 40, lambda i, y: jnp.sort(jnp.sin(y) + i), x)

    assert sum(env_step_parts.kernels(_scan_text(looped), 7).values()) >= 40


@pytest.mark.slow
def test_still_physics_leaves_the_state_and_the_env_runs(tmp_path):
    out = tmp_path / "parts.json"
    env_step_parts.main(
        [
            "--batch-sizes",
            "2",
            "--steps",
            "6",
            "--repeats",
            "1",
            "--policies",
            "direct",
            "--physics-impl",
            "jax",
            "--out",
            str(out),
        ]
    )
    record = json.loads(out.read_text())["policies"]["direct"]["2"]
    assert set(record) >= {"physics", "env", "env_without_physics", "env_over_physics_ms"}
    # the physics is what the env adds a solver to: the identity step has fewer kernels
    assert record["env_without_physics"]["kernels"] < record["env"]["kernels"]
    assert all(record[k]["ms_per_step"] > 0 for k in ("physics", "env", "env_without_physics"))


def test_bad_policy_is_one_sentence():
    run = subprocess.run(
        [sys.executable, "benchmarks/env_step_parts.py", "--policies", "walker"],
        cwd=REPO_ROOT,
        env=subprocess_env(),
        capture_output=True,
        text=True,
    )
    assert run.returncode == 2
    assert run.stderr.strip().splitlines()[-1].startswith("error: --policies: unknown 'walker'")
