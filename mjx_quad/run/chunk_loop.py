"""The host's loop over a training program's chunks, shared by the command line and the study.

A run is `Training.num_chunks` calls of its compiled chunk, each given its index; the host
looks at the state between calls (progress, checkpoints, curves, a signal to stop). The loop
is a generator so that the caller's work after a chunk runs before the next one starts.
"""

import dataclasses
import time
from collections.abc import Callable, Iterator
from typing import Any

import jax
import numpy as np

from mjx_quad.learn.make_train import Training


@dataclasses.dataclass(frozen=True)
class ChunkEnd:
    """What the loop hands back after each chunk."""

    index: int  # the chunk just run (0-based), also the curve point it recorded
    state: Any  # the runs' state after it, computed (the next chunk donates it)
    seconds: float  # wall time from the start of the loop's first chunk to this one's end


def run_chunks(
    training: Training, chunk: Callable, state: Any, first: int = 0
) -> Iterator[ChunkEnd]:
    """Chunks `first` .. `training.num_chunks - 1` of `chunk` (compiled, donating its state),
    yielding after each one once its state is computed."""
    start = time.perf_counter()
    for i in range(first, training.num_chunks):
        state = jax.block_until_ready(chunk(state, np.int32(i)))
        yield ChunkEnd(i, state, time.perf_counter() - start)
