"""mjx_quad: the planar quadruped of Zhang et al. in MuJoCo MJX, trained with TD3 and one-step
DDPG in JAX (docs/MODEL.md)."""

import importlib.util

from mjx_quad import upstream_workarounds  # noqa: F401  (first: silences mujoco-mjx's Warp lines)

# `gymnasium.make("mjx_quad/PlanarQuadruped-v0")` once this package is imported, where the
# optional gymnasium is installed (`mjx_quad.gym_env` itself loads only when an env is made)
if importlib.util.find_spec("gymnasium") is not None:
    import gymnasium

    if "mjx_quad/PlanarQuadruped-v0" not in gymnasium.registry:
        gymnasium.register(
            "mjx_quad/PlanarQuadruped-v0", entry_point="mjx_quad.gym_env:PlanarQuadrupedEnv"
        )
