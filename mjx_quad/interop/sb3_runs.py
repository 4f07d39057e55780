"""Stable-Baselines3's TD3 on the Gymnasium env, set up as the package's TD3: `sb3_arguments`
maps each of ours' TD3 settings to its SB3 argument (`SB3_CANNOT_EXPRESS` says what it cannot
match), and `run_sb3` learns in chunks of `eval_every` env steps, each followed by a noise-free
evaluation on a separate env instance (`benchmarks/sb3_td3.py`, `sb3_baseline`, compares it with
ours).
"""

import importlib
import time
from types import ModuleType

import numpy as np

from mjx_quad.errors import exit_bad_input
from mjx_quad.learn.config import TrainConfig
from mjx_quad.learn.make_train import updates_per_iteration

MISSING_SB3 = (
    'stable_baselines3 is not installed: run pip install -e ".[baselines]" '
    "(on a CPU machine run pip install torch==2.13.0 first, the CPU build)"
)


# What SB3's TD3 cannot set to match ours (or does differently), given in the JSON.
SB3_CANNOT_EXPRESS = {
    "normalize_observations": "no running observation normalization inside TD3 (VecNormalize "
    "would be its stand-in); ours is off by default, so both train on raw observations",
    "buffer_dtype": "SB3's replay buffer stores the observation space's dtype (float32); "
    "ours can store bfloat16 (float32 by default)",
    "matmul_precision": "torch on the CPU computes float32 ('highest'); ours' default",
    "nonfinite transitions": "ours leaves a step whose physics went non-finite out of the "
    "replay buffer; SB3 stores every transition",
    "random phase": "SB3 adds the exploration noise (then clips) to its uniform warm-up "
    "actions too; ours' first random_steps actions are uniform alone",
    "separate actor/critic learning rates": "neither has them: one Adam step size for both",
}


def import_sb3() -> ModuleType:
    """`stable_baselines3`, or exit 2 with the install instruction."""
    try:
        return importlib.import_module("stable_baselines3")
    except ImportError:
        exit_bad_input(MISSING_SB3)


def sb3_arguments(cfg: TrainConfig) -> dict:
    """SB3 `TD3(...)` keyword arguments (JSON-ready) from ours' TD3 config, one per setting.

    `action_noise_sigma` becomes `action_noise=NormalActionNoise(0, sigma)` and `policy_kwargs`'
    activation is torch's ReLU (SB3's default), in `make_sb3_model`.
    """
    c = cfg.td3
    if c.normalize_observations:
        raise ValueError("SB3's TD3 has no observation normalization: train ours without it")
    if cfg.num_envs != 1:
        raise ValueError("the SB3 baseline steps one env, as the paper's protocol")
    return {
        "learning_rate": c.learning_rate,  # Adam, actor and critics
        "buffer_size": cfg.buffer_size,
        "learning_starts": cfg.random_steps,  # uniform actions, no updates, before this
        "batch_size": c.batch_size,
        "tau": c.tau,
        "gamma": c.discount,
        "train_freq": [1, "step"],  # one env step, then the updates
        "gradient_steps": updates_per_iteration(cfg),  # updates_per_step * num_envs
        "policy_delay": c.policy_delay,
        "target_policy_noise": c.policy_noise,
        "target_noise_clip": c.noise_clip,
        "action_noise_sigma": c.exploration_noise,  # std of N(0, sigma) on the [-1, 1] action
        "policy_kwargs": {
            "net_arch": {"pi": list(c.actor_hidden), "qf": list(c.critic_hidden)},
            "n_critics": c.num_critics,
        },
    }


def make_sb3_model(sb3: ModuleType, env, hp: dict, seed: int):
    """SB3's TD3 on `env` with the mapped hyperparameters `hp` (see `sb3_arguments`)."""
    import torch
    from stable_baselines3.common.logger import Logger
    from stable_baselines3.common.noise import NormalActionNoise

    kwargs = {k: v for k, v in hp.items() if k != "action_noise_sigma"}
    size = env.action_space.shape[0]
    noise = NormalActionNoise(np.zeros(size), hp["action_noise_sigma"] * np.ones(size))
    kwargs["train_freq"] = tuple(hp["train_freq"])
    kwargs["policy_kwargs"] = {**hp["policy_kwargs"], "activation_fn": torch.nn.ReLU}
    model = sb3.TD3("MlpPolicy", env, action_noise=noise, seed=seed, device="cpu", **kwargs)
    # SB3's default logger makes a new empty folder in the temp dir at every learn() call
    model.set_logger(Logger(folder=None, output_formats=[]))
    return model


def eval_velocities(rng: np.random.Generator, cfg: TrainConfig) -> np.ndarray:
    """One evaluation's desired speeds: `eval_episodes` fresh draws from U(v_min, v_max)."""
    return rng.uniform(cfg.task.v_min, cfg.task.v_max, cfg.eval_episodes)


def evaluate_sb3(model, env, velocities: np.ndarray) -> np.ndarray:
    """Return of each episode of the deterministic actor, one per desired speed."""
    returns = []
    for v_d in velocities:
        obs, _ = env.reset(options={"v_d": float(v_d)})
        total, done = 0.0, False
        while not done:
            action, _ = model.predict(obs, deterministic=True)
            obs, reward, terminated, truncated, _ = env.step(action)
            total += reward
            done = terminated or truncated
        returns.append(total)
    return np.array(returns)


def run_sb3(sb3: ModuleType, cfg: TrainConfig, hp: dict, seed: int) -> dict:
    """One SB3 run: learn `eval_every` steps at a time, evaluating after each chunk."""
    import gymnasium

    from mjx_quad.interop.gym_env import ENV_ID

    settings = {"policy": cfg.policy, "early_stop": cfg.early_stop}
    settings |= {"task": cfg.task, "physics": cfg.physics}
    train_env, eval_env = gymnasium.make(ENV_ID, **settings), gymnasium.make(ENV_ID, **settings)
    eval_env.reset(seed=seed + 10_000)
    rng = np.random.default_rng([seed, 1])
    model = make_sb3_model(sb3, train_env, hp, seed)
    steps, returns, velocities, chunk_end_s = [], [], [], []
    eval_s = 0.0
    start = time.perf_counter()
    for _ in range(cfg.num_evaluations):
        model.learn(cfg.eval_every, reset_num_timesteps=False, progress_bar=False)
        eval_start = time.perf_counter()
        v = eval_velocities(rng, cfg)
        returns.append(float(evaluate_sb3(model, eval_env, v).mean()))
        eval_s += time.perf_counter() - eval_start
        steps.append(int(model.num_timesteps))
        velocities.append(v.tolist())
        chunk_end_s.append(time.perf_counter() - start)
        label = f"sb3 {cfg.policy} seed {seed}"
        print(f"{label}: {steps[-1]} steps, eval {returns[-1]:.1f}", flush=True)
    return {
        "eval_steps": steps,
        "eval_returns": returns,
        "eval_velocities": velocities,
        "chunk_end_s": chunk_end_s,
        "eval_s": eval_s,
        "updates": int(model._n_updates),
    }
