"""`upstream_workarounds`: failed orbax reads' reports dropped (only those); mjx imports quietly;
jax's `device_put_replicated` put back for brax."""

import ast
import logging
import sys
import types
import warnings
from pathlib import Path

import jax
import numpy as np

from mjx_quad import upstream_workarounds


def _info(name: str, exc: BaseException):
    return types.SimpleNamespace(
        exc_type=type(exc),
        exc_value=exc,
        exc_traceback=None,
        err_msg=None,
        object=types.SimpleNamespace(__name__=name),
    )


def test_unraisable_reports_of_orbax_reads_are_dropped_and_others_passed_on(monkeypatch):
    seen = []
    monkeypatch.setattr(sys, "unraisablehook", lambda info: seen.append(info.object.__name__))
    upstream_workarounds.quiet_failed_reads()
    upstream_workarounds.quiet_failed_reads()  # twice: still one wrapper
    sys.unraisablehook(_info("_read_array_index_and_device_put", Exception("read error")))
    sys.unraisablehook(_info("something_else", RuntimeError("Event loop is closed")))
    sys.unraisablehook(_info("a_real_problem", ValueError("kept")))
    assert seen == ["a_real_problem"]


def test_asyncio_reports_of_orbax_read_errors_are_dropped_and_others_kept(caplog):
    upstream_workarounds.quiet_failed_reads()
    log = logging.getLogger("asyncio")
    with caplog.at_level(logging.ERROR, logger="asyncio"):
        log.error(
            "_GatheringFuture exception was never retrieved\nfuture: <_GatheringFuture finished "
            'exception=Exception("Encountered error while reading array index: (slice(0, 2, 1),)")>'
        )
        log.error(
            "Task exception was never retrieved\nfuture: <Task finished exception=KeyError()>"
        )
    assert [r.getMessage().splitlines()[0] for r in caplog.records] == [
        "Task exception was never retrieved"
    ]


def test_importing_the_package_prints_nothing_from_mujoco_mjx():
    """mujoco-mjx 4.x prints two "Failed to import warp" lines on import without `warp`."""
    import subprocess

    code = "import mjx_quad; from mujoco import mjx; import mjx_quad.sim.env"
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert done.stdout == ""


def test_device_put_replicated_stacks_each_leaf_once_per_device():
    devices = jax.local_devices()
    tree = {"w": np.arange(6.0, dtype=np.float32).reshape(2, 3), "step": np.int32(7)}
    ours = upstream_workarounds.device_put_replicated(tree, devices)
    assert ours["w"].shape == (len(devices), 2, 3) and ours["step"].shape == (len(devices),)
    np.testing.assert_array_equal(ours["w"][0], tree["w"])
    assert int(ours["step"][-1]) == 7
    summed = jax.pmap(lambda t: t["w"].sum() + t["step"])(ours)  # brax's use: pmapped over it
    np.testing.assert_allclose(summed, np.full(len(devices), 15.0 + 7))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        native = getattr(jax, "device_put_replicated", None)  # jax's own, up to jax 0.10
        theirs = None if native is None else native(tree, devices)
    if theirs is not None:
        for a, b in zip(jax.tree.leaves(ours), jax.tree.leaves(theirs), strict=True):
            np.testing.assert_array_equal(a, b)
            assert a.dtype == b.dtype


def test_device_put_replicated_restored_only_where_jax_lacks_it(monkeypatch):
    monkeypatch.setattr(jax, "device_put_replicated", None, raising=False)  # as on jax 0.11
    upstream_workarounds.restore_device_put_replicated()
    assert jax.device_put_replicated is upstream_workarounds.device_put_replicated
    own = object()
    monkeypatch.setattr(jax, "device_put_replicated", own, raising=False)
    upstream_workarounds.restore_device_put_replicated()
    assert jax.device_put_replicated is own


def _top_level_imports(path: Path) -> list[str]:
    names = []
    for node in ast.parse(path.read_text()).body:
        if isinstance(node, ast.Import):
            names += [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom) and node.level == 0:
            names.append(node.module)
    return names


def test_every_benchmark_imports_the_package_before_mujoco_or_brax():
    """Else mujoco-mjx's Warp lines open the script's output (brax imports `mujoco.mjx`)."""
    late = []
    for path in sorted((Path(__file__).parents[1] / "benchmarks").glob("*.py")):
        roots = [name.split(".")[0] for name in _top_level_imports(path)]
        loads_mjx = [i for i, root in enumerate(roots) if root in ("mujoco", "brax")]
        if loads_mjx and ("mjx_quad" not in roots or roots.index("mjx_quad") > loads_mjx[0]):
            late.append(path.name)
    assert late == []
