"""MuJoCo MJX, imported without the lines its optional Warp backend prints when Warp is absent.

mujoco-mjx 4.x imports its Warp (GPU) backend with `mujoco.mjx` and prints "Failed to import
warp: ..." and "Failed to import mujoco_warp: ..." on stdout when the `warp` package is not
installed, at every start of every command. This package runs MJX's JAX backend only, so those
two lines say nothing to its users. `mjx_quad/__init__.py` imports this module first, so any
later `from mujoco import mjx` finds the module loaded and prints nothing. It can go once
mujoco-mjx imports Warp lazily or quietly.
"""

import contextlib
import io

with contextlib.redirect_stdout(io.StringIO()):
    from mujoco import mjx  # noqa: F401
