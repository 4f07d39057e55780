"""Sharded training over 8 forced CPU devices gives the unsharded results."""

import json

import jax
import numpy as np

from mjx_quad.run.sharding import make_mesh, seed_sharding, shapes_only


def test_mesh_uses_the_devices_that_divide_seeds_and_envs():
    devices = jax.devices() * 8  # stand-ins: only the shape is checked
    assert make_mesh(4, 2, devices).devices.shape == (4, 2)
    assert make_mesh(5, 10, devices).devices.shape == (5, 1)
    assert make_mesh(3, 1, devices).devices.shape == (3, 1)
    assert make_mesh(16, 4, devices).devices.shape == (8, 1)


def test_shapes_only_keeps_shapes_and_dtypes_and_drops_the_sharding():
    tree = {"a": jax.device_put(np.zeros((4, 3), np.float32), seed_sharding(4)), "b": np.int32(1)}
    shapes = shapes_only(tree)
    assert shapes["a"].shape == (4, 3) and shapes["a"].dtype == np.float32
    assert shapes["b"].shape == () and shapes["b"].dtype == np.int32
    assert shapes["a"].sharding is None


def test_cli_run_sharded_over_8_devices_equals_the_unsharded_run(cli_runs, sharded_run):
    """The tiny TD3 run of the CLI fixture (2 seeds x 2 envs), again with 8 CPU devices: the
    seeds and the envs are split over a 2 x 2 mesh, and the curves match the one-device run."""
    out = sharded_run
    summary = json.loads((out / "summary.json").read_text())
    assert summary["devices"] == 4  # 2 seeds x 2 envs
    sharded = json.loads((out / "curves.json").read_text())
    plain = json.loads((cli_runs["structured"] / "curves.json").read_text())
    assert sharded["eval_steps"] == plain["eval_steps"]
    # Equal to float tolerance in the first chunk: partitioned programs fuse and sum in another
    # order, and the contact dynamics amplify that. The first training episodes act at random
    # for their first half (seen: 3e-3 apart); the first evaluation follows 22 updates (seen:
    # 0.12 apart). Later chunks drift further apart, as two float-different runs of a chaotic
    # system do, so they are not compared.
    a, b = np.array(sharded["train_returns"]), np.array(plain["train_returns"])
    np.testing.assert_allclose(a[:, 0], b[:, 0], rtol=0.01, atol=0.05)
    a, b = np.array(sharded["eval_returns"]), np.array(plain["eval_returns"])
    np.testing.assert_allclose(a[:, 0], b[:, 0], rtol=0.1, atol=0.2)
