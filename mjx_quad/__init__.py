"""mjx_quad: the planar quadruped of Zhang et al. in MuJoCo MJX, trained with TD3 and one-step
DDPG in JAX (docs/MODEL.md)."""

from mjx_quad import upstream_workarounds  # noqa: F401  (first: silences mujoco-mjx's Warp lines)
