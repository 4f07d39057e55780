"""Answers to three upstream behaviours, each to be deleted when its upstream changes.

1. **mujoco-mjx's Warp import lines.** mujoco-mjx 4.x imports its optional Warp (GPU) backend
   with `mujoco.mjx` and prints "Failed to import warp: ..." and "Failed to import
   mujoco_warp: ..." on stdout when `warp` is not installed, at every start of every command.
   This package runs MJX's JAX backend only, so those lines say nothing to its users. Importing
   this module (`mjx_quad/__init__.py` does it first) loads `mujoco.mjx` with stdout captured,
   so any later `from mujoco import mjx` prints nothing. It can go once mujoco-mjx imports Warp
   lazily or quietly.
2. **A failed orbax read's leftovers** (`quiet_failed_reads`, called by `checkpoints.restore`).
   When orbax (0.12) fails to read an array, the other reads of that restore are left as
   coroutines and gathered futures that hold the error. Each is reported when the garbage
   collector gets to it, often at the interpreter's exit: through `sys.unraisablehook`
   ("Exception ignored in: <coroutine _read_array_index_and_device_put>", or "Event loop is
   closed" once orbax's loop has closed), through asyncio's logger ("_GatheringFuture exception
   was never retrieved"), and, for a read that never started, as a RuntimeWarning ("coroutine
   '_read_array_index_and_device_put' was never awaited"). Each is a traceback with a TensorStore
   spec of about 60 lines, printed under the run's own one-sentence error. `quiet_failed_reads`
   drops these reports, and only these. It can go once orbax cancels a failed restore's
   remaining reads.
3. **brax 0.14 calls `jax.device_put_replicated`**, which jax 0.11 removed (brax issue #671):
   its PPO and SAC stop with an AttributeError before their first step on the GPU image's jax.
   `restore_device_put_replicated` (called by `benchmarks/brax_baselines.py`) puts back a
   function of the same contract, built on `jax.device_put` as jax's migration guide says, only
   where jax lacks one. It can go once brax stops calling it.
"""

import contextlib
import io
import logging
import sys
import warnings

import jax
import jax.numpy as jnp
import numpy as np
from jax.sharding import Mesh, NamedSharding, PartitionSpec

with contextlib.redirect_stdout(io.StringIO()):
    from mujoco import mjx  # noqa: F401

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


def device_put_replicated(x, devices):
    """`x` (a pytree) stacked once per device along a new leading axis, sharded over `devices`."""
    sharding = NamedSharding(Mesh(np.array(devices), ("replica",)), PartitionSpec("replica"))
    return jax.tree.map(lambda leaf: jax.device_put(jnp.stack([leaf] * len(devices)), sharding), x)


def restore_device_put_replicated() -> None:
    """Give jax a `device_put_replicated` again where it has none (idempotent)."""
    with warnings.catch_warnings():  # jax 0.9 warns that its own is deprecated when it is read
        warnings.simplefilter("ignore", DeprecationWarning)
        present = getattr(jax, "device_put_replicated", None) is not None
    if not present:
        jax.device_put_replicated = device_put_replicated
