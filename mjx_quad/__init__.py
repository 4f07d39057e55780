"""mjx_quad: the planar quadruped of Zhang et al. in MuJoCo MJX, trained with TD3 and one-step
DDPG in JAX (docs/MODEL.md)."""

import importlib.util
import os

# MuJoCo picks its offscreen GL backend when it is first imported (just below): EGL renders on a
# machine without a display (a GPU driver's, or Mesa's software EGL), for `mjx_quad.analysis.render`
os.environ.setdefault("MUJOCO_GL", "egl")

from mjx_quad import upstream_workarounds  # noqa: E402, F401  (first: mjx's Warp lines)

# `gymnasium.make("mjx_quad/PlanarQuadruped-v0")` once this package is imported, where the
# optional gymnasium is installed (`mjx_quad.interop.gym_env` itself loads only when an env is made)
if importlib.util.find_spec("gymnasium") is not None:
    import gymnasium

    if "mjx_quad/PlanarQuadruped-v0" not in gymnasium.registry:
        gymnasium.register(
            "mjx_quad/PlanarQuadruped-v0", entry_point="mjx_quad.interop.gym_env:PlanarQuadrupedEnv"
        )
