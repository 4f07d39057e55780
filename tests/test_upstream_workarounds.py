"""`upstream_workarounds`: failed orbax reads' reports dropped (only those); mjx imports quietly."""

import logging
import sys
import types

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

    code = "import mjx_quad; from mujoco import mjx; import mjx_quad.env"
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert done.stdout == ""
