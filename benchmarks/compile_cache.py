"""The benchmarks' compilation cache: only where `JAX_COMPILATION_CACHE_DIR` names a folder.

Unset or empty, a benchmark times a cold compile: no executable cache and, on a GPU, no XLA
autotuning cache either (`mjx_quad.compilation_cache` says why JAX alone would still write one).
"""

import os
import sys

from mjx_quad.cli_config import ConfigError
from mjx_quad.compilation_cache import use_compilation_cache


def follow_environment() -> str | None:
    """Set JAX's cache from the environment and return its folder (None: no cache).

    A folder that cannot be used ends the benchmark with one sentence and exit code 1.
    """
    try:
        return use_compilation_cache(os.environ, default=False)
    except ConfigError as err:
        sys.exit(f"error: {err}.")
