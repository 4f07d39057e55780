"""The benchmarks' compilation cache: only where `JAX_COMPILATION_CACHE_DIR` names a folder.

Unset, JAX's own setting stands (no cache unless the caller configured one). Empty, there is
no cache at all: no executable cache and, on a GPU, no XLA autotuning cache either
(`mjx_quad.compilation_cache` says why JAX alone would still write one). So a benchmark times a
cold compile unless the variable names a folder.
"""

import os

import jax

from mjx_quad.cli_config import ConfigError, exit_bad_input
from mjx_quad.compilation_cache import VARIABLE, use_compilation_cache


def follow_environment() -> str | None:
    """Set JAX's cache from the environment and return its folder (None: no cache).

    A folder that cannot be used ends the benchmark with one sentence and exit code 2, as
    other bad input does.
    """
    if VARIABLE not in os.environ:
        return jax.config.jax_compilation_cache_dir or None
    try:
        return use_compilation_cache(os.environ, use_default_folder=False)
    except ConfigError as err:
        exit_bad_input(err)
