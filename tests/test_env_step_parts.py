"""benchmarks/env_step_parts.py: the kernel count of an HLO entry computation, a tiny run whose
three programs agree with what they claim, and one sentence for a bad flag."""

import json
import subprocess
import sys

import jax
import jax.numpy as jnp
from command_line_runs import REPO_ROOT, subprocess_env

from mjx_quad.run import step_parts as env_step_parts


def test_kernels_counts_device_instructions_of_the_entry_only():
    text = jax.jit(lambda x: jnp.sin(x) @ x.T + 1.0).lower(jnp.ones((4, 4))).compile().as_text()
    counted = env_step_parts.kernels(text)
    assert sum(counted.values()) >= 1
    assert not set(counted) & env_step_parts._NOT_KERNELS
    # a fused computation's own instructions are not counted: fewer kernels than HLO lines
    assert sum(counted.values()) < text.count(" = ")


def test_still_physics_leaves_the_state_and_the_env_runs(tmp_path):
    out = tmp_path / "parts.json"
    env_step_parts.main(
        [
            "--batch-sizes",
            "2",
            "--steps",
            "2",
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
    assert run.stderr.strip().splitlines()[-1].startswith("error: unknown policy 'walker'")
