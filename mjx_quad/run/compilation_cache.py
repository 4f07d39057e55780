"""Where JAX's persistent compilation cache goes, chosen from the environment.

The cache holds XLA's executables and, on a GPU, XLA's per-fusion autotuning results (JAX puts
them in `<cache>/xla_gpu_per_fusion_autotune_cache_dir`). The autotuning is most of a program's
first compile on a GPU, and its results carry over to other programs made of the same fusions.

JAX tests the cache path against None in one place and for truth in another, so
`JAX_COMPILATION_CACHE_DIR=` (empty) turns off the executable cache but still writes the
autotuning cache to `./xla_gpu_per_fusion_autotune_cache_dir` in the working directory.
`use_compilation_cache` sets the path to None instead, so empty means no cache at all.
"""

import os
import sys
from collections.abc import Mapping
from pathlib import Path

import jax

from mjx_quad.errors import ConfigError, exit_bad_input

VARIABLE = "JAX_COMPILATION_CACHE_DIR"


def compilation_cache_dir(
    environ: Mapping[str, str], use_default_folder: bool = True
) -> tuple[str, bool]:
    """The cache folder ("" for none), and whether the user chose it.

    `JAX_COMPILATION_CACHE_DIR` wins (empty turns the cache off). Unset, the cache lives in
    `$XDG_CACHE_HOME/mjx_quad/jax` (`~/.cache/mjx_quad/jax`), or nowhere if not
    `use_default_folder`.
    """
    if VARIABLE in environ:
        return environ[VARIABLE], True
    if not use_default_folder:
        return "", False
    cache_home = environ.get("XDG_CACHE_HOME") or str(Path("~/.cache").expanduser())
    return str(Path(cache_home) / "mjx_quad" / "jax"), False


def _folder_problem(path: Path) -> str | None:
    """Why `path` cannot hold a cache (made if missing), or None if it can."""
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        return err.strerror or str(err)
    return None if os.access(path, os.W_OK) else "not writable"


def use_compilation_cache(
    environ: Mapping[str, str], use_default_folder: bool = True
) -> str | None:
    """Point JAX's persistent cache at `compilation_cache_dir(environ, ...)`; return it.

    The training CLI keeps the default folder; without it (`use_default_folder=False`) there is
    no cache unless `JAX_COMPILATION_CACHE_DIR` names a folder. A folder the user named that
    cannot be used is a ConfigError; the default one only warns, and the run goes on without a
    cache. A remote folder (`gs://...`) goes to JAX unchecked.
    """
    path, chosen = compilation_cache_dir(environ, use_default_folder)
    problem = _folder_problem(Path(path)) if path and "://" not in path else None
    if problem and chosen:
        raise ConfigError(
            f"{VARIABLE}={path} cannot be used as a compilation cache "
            f"({problem}): name a writable folder, or set it empty to turn the cache off"
        )
    if problem:
        print(f"warning: no compilation cache, {path} cannot be used ({problem})", file=sys.stderr)
        path = ""
    jax.config.update("jax_compilation_cache_dir", path or None)
    return path or None


def follow_environment() -> str | None:
    """The benchmarks' cache: set from `JAX_COMPILATION_CACHE_DIR` only where it is set, and
    return its folder (None: no cache).

    Unset, JAX's own setting stands (no cache unless the caller configured one); empty, no cache
    at all, so a benchmark times a cold compile unless the variable names a folder. A folder that
    cannot be used ends the benchmark with one sentence and exit code 2, as other bad input does.
    """
    if VARIABLE not in os.environ:
        return jax.config.jax_compilation_cache_dir or None
    try:
        return use_compilation_cache(os.environ, use_default_folder=False)
    except ConfigError as err:
        exit_bad_input(err)
