"""Silence what a failed orbax read leaves behind, so a damaged checkpoint costs one sentence.

When orbax (0.12) fails to read an array, the other reads of that restore are left as
coroutines and gathered futures that hold the error. Each is reported when the garbage
collector gets to it, often at the interpreter's exit: through `sys.unraisablehook` ("Exception
ignored in: <coroutine _read_array_index_and_device_put>", or "Event loop is closed" once
orbax's loop has closed), through asyncio's logger ("_GatheringFuture exception was never
retrieved"), and, for a read that never started, as a RuntimeWarning ("coroutine
'_read_array_index_and_device_put' was never awaited"). Each report is a traceback with a
TensorStore spec of about 60 lines, printed under the run's own sentence. `quiet_failed_reads`
drops these reports, and only these.
"""

import logging
import sys
import warnings

_ORBAX_READ = "_read_array_index_and_device_put"  # orbax's coroutine that reads one array
_ORBAX_READ_ERROR = "Encountered error while reading array index"  # what it raises
_CLOSED_LOOP = "Event loop is closed"
NEVER_AWAITED = f"coroutine '{_ORBAX_READ}' was never awaited"  # a warnings filter's message regex


def _is_leftover(info) -> bool:
    closed_loop = info.exc_type is RuntimeError and str(info.exc_value) == _CLOSED_LOOP
    return closed_loop or getattr(info.object, "__name__", "") == _ORBAX_READ


class _LeftoverFutures(logging.Filter):
    """Drops asyncio's "exception was never retrieved" records of orbax's read errors."""

    def filter(self, record: logging.LogRecord) -> bool:
        text = record.getMessage()
        return not ("exception was never retrieved" in text and _ORBAX_READ_ERROR in text)


def quiet_failed_reads() -> None:
    """From now on, drop the reports of failed orbax reads' leftovers (idempotent)."""
    previous = sys.unraisablehook
    if not getattr(previous, "quiets_orbax", False):

        def hook(info) -> None:
            if not _is_leftover(info):
                previous(info)

        hook.quiets_orbax = True
        sys.unraisablehook = hook
    warnings.filterwarnings("ignore", NEVER_AWAITED, RuntimeWarning)
    asyncio_log = logging.getLogger("asyncio")
    if not any(isinstance(f, _LeftoverFutures) for f in asyncio_log.filters):
        asyncio_log.addFilter(_LeftoverFutures())
