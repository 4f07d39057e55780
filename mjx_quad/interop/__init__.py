"""The task for other libraries: a Gymnasium env on native MuJoCo (`gym_env`, registered as
`mjx_quad/PlanarQuadruped-v0`), a brax env (`brax_env`), and the baselines trained on them:
Stable-Baselines3's TD3 (`sb3_runs`, compared with ours by `sb3_baseline`) and brax's PPO and
SAC (`brax_training`, scored by `brax_baseline`).

May import every other subpackage and the base modules; nothing of the package imports it
(`mjx_quad/__init__.py` registers the Gymnasium env by its module's name).
"""
