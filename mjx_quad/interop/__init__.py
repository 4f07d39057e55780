"""The task for other libraries: a Gymnasium env on native MuJoCo (`gym_env`, registered as
`mjx_quad/PlanarQuadruped-v0`), a brax env (`brax_env`), and the baselines trained with them
(`sb3_baseline`: Stable-Baselines3's TD3; `brax_baseline`: brax's PPO and SAC).

May import every other subpackage; nothing imports it (except `mjx_quad/__init__.py`'s
registration, by name).
"""
