"""Sharded training over 8 forced CPU devices gives the unsharded results."""

import json
import os
import subprocess
import sys
from pathlib import Path

import jax

from mjx_quad.sharding import make_mesh


def test_mesh_uses_the_devices_that_divide_seeds_and_envs():
    devices = jax.devices() * 8  # stand-ins: only the shape is checked
    assert make_mesh(4, 2, devices).devices.shape == (4, 2)
    assert make_mesh(5, 10, devices).devices.shape == (5, 1)
    assert make_mesh(3, 1, devices).devices.shape == (3, 1)
    assert make_mesh(16, 4, devices).devices.shape == (8, 1)


def test_sharded_run_over_8_devices_equals_the_unsharded_run():
    env = dict(os.environ, XLA_FLAGS="--xla_force_host_platform_device_count=8")
    env["JAX_PLATFORMS"] = "cpu"
    script = Path(__file__).with_name("sharded_check.py")
    root = str(script.parent.parent)
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [root, env.get("PYTHONPATH")]))
    done = subprocess.run(
        [sys.executable, str(script)], env=env, capture_output=True, text=True, timeout=600
    )
    assert done.returncode == 0, done.stderr[-2000:]
    result = json.loads(done.stdout.strip().splitlines()[-1])
    assert result["devices"] == 8 and result["devices_used"] == 8
    assert result["obs_devices"] == 8 and "seeds" in result["obs_spec"]
    # Equal to float tolerance: partitioned matmuls sum in another order (~1e-5 in the
    # gradients; Adam turns a near-zero gradient of either sign into a full lr step), which the
    # contact dynamics of an evaluation episode amplify a little.
    assert result["counts_diff"] == 0.0
    assert result["param_diff"] < 1e-2 and result["train_return_diff"] < 1e-2  # Adam steps ~ lr
    assert result["eval_return_relative_diff"] < 0.1
    assert result["buffer_size"] == [40, 40, 40, 40]
