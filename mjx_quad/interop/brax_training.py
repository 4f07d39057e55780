"""One run of brax's own PPO or SAC on the quadruped (`run_one`), with our evaluation
(`rollout.evaluate`, `EVAL_EPISODES` episodes of the deterministic policy) at each of its
points, and the times it took; `brax_baseline` (`benchmarks/brax_baselines.py`) schedules and
scores the runs.
"""

import functools
import math
import statistics
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import jax
import numpy as np
from brax.training import checkpoint as brax_checkpoint
from brax.training import types as brax_types
from brax.training.acme import running_statistics
from brax.training.agents.ppo import networks as ppo_networks
from brax.training.agents.ppo import train as ppo
from brax.training.agents.sac import networks as sac_networks
from brax.training.agents.sac import train as sac

from mjx_quad import upstream_workarounds
from mjx_quad.interop.brax_env import BraxQuadruped
from mjx_quad.learn.config import TrainConfig
from mjx_quad.sim.env import EnvConfig, QuadrupedEnv, TaskConfig
from mjx_quad.sim.rollout import evaluate

upstream_workarounds.restore_device_put_replicated()  # brax 0.14's PPO and SAC on jax >= 0.11


EVAL_EPISODES = TrainConfig.eval_episodes  # the study's episodes per evaluation (10)


def schedule(total_steps: int, round_steps: int, max_points: int, head: int = 0) -> tuple:
    """(points, rounds per point, env steps done) for brax's loop: `round_steps` env steps per
    update round (PPO) or actor step (SAC), `head` steps before the first round (SAC's prefill).
    Rounds are grouped so that at most `max_points` points cover at least `total_steps`."""
    rounds = max(1, math.ceil((total_steps - head) / round_steps))
    per_point = math.ceil(rounds / max_points)
    points = math.ceil(rounds / per_point)
    return points, per_point, head + points * per_point * round_steps


def make_evaluator(policy: str, early_stop: bool, episode_steps: int) -> Callable:
    """Jitted (make_policy, params, key) -> per-episode returns of our evaluation
    (`rollout.evaluate`, `EVAL_EPISODES` episodes, the deterministic policy)."""
    task = TaskConfig(episode_steps=episode_steps)
    env = QuadrupedEnv(EnvConfig(policy=policy, early_stop=early_stop, task=task))
    to_env = (lambda u: 0.5 * (u + 1.0)) if env.policy.action_low == 0.0 else (lambda u: u)

    @functools.partial(jax.jit, static_argnums=0)
    def returns(make_policy, params, key):
        act = make_policy(params, deterministic=True)
        actor = lambda x: to_env(act(x, key)[0])  # noqa: E731 (deterministic: key unused)
        return evaluate(env, actor, key, EVAL_EPISODES, early_stop).episode_return

    return returns


class Curve:
    """The points of one run: our evaluation at each, brax's metrics, and the time we took."""

    def __init__(self, evaluator: Callable, seed: int, on_point: Callable | None = None):
        self.evaluator, self.key = evaluator, jax.random.PRNGKey(10_000 + seed)
        self.on_point = on_point  # called with the points after each evaluation
        self.points: dict[int, dict] = {}
        self.own_s = 0.0  # seconds spent in our evaluations (kept out of the wall time)
        self.first_eval_s = None  # the first call: compile + run
        self.last = None  # (step, make_policy, params, key) of the latest evaluation

    def evaluate(self, step: int, make_policy: Callable, params) -> None:
        """Our evaluation of the policy brax has at `step` (none at step 0: the study's curves
        start at the first evaluation after training began)."""
        if step == 0:
            return
        start = time.perf_counter()
        key = jax.random.fold_in(self.key, step)
        returns = np.asarray(self.evaluator(make_policy, tuple(params), key), float)
        self.last = (step, make_policy, tuple(params), key)
        seconds = time.perf_counter() - start
        self.own_s += seconds
        self.first_eval_s = seconds if self.first_eval_s is None else self.first_eval_s
        point = self.points.setdefault(step, {})
        point.update(eval_return=float(returns.mean()), eval_returns=returns.tolist())
        if self.on_point is not None:
            self.on_point(self.points)

    def progress(self, step: int, metrics: dict) -> None:
        """brax's metrics at `step` (its own evaluation where it ran one)."""
        point = self.points.setdefault(step, {})
        names = ("eval/episode_reward", "eval/epoch_eval_time", "training/walltime", "training/sps")
        for name in names:
            if name in metrics:
                point[name.replace("/", "_")] = float(metrics[name])


def train_ppo(env, hp: dict, total: int, seed: int, max_points: int, curve: Curve, length: int):
    """brax's PPO; our evaluation in its `policy_params_fn`."""
    hp = dict(hp)
    factory = functools.partial(
        ppo_networks.make_ppo_networks,
        policy_hidden_layer_sizes=tuple(hp.pop("policy_hidden_layer_sizes")),
        value_hidden_layer_sizes=tuple(hp.pop("value_hidden_layer_sizes")),
    )
    round_steps = hp["batch_size"] * hp["unroll_length"] * hp["num_minibatches"]
    points, per_point, _ = schedule(total, round_steps, max_points)
    _, params, _ = ppo.train(
        environment=env,
        num_timesteps=points * per_point * round_steps,
        episode_length=length,
        num_evals=points + 1,
        deterministic_eval=True,
        network_factory=factory,
        seed=seed,
        progress_fn=curve.progress,
        policy_params_fn=curve.evaluate,
        **hp,
    )
    return round_steps * per_point, params


def train_sac(env, hp: dict, total: int, seed: int, max_points: int, curve: Curve, length: int):
    """brax's SAC; each point's params through its checkpoints, our evaluation in
    `progress_fn`."""
    hp = dict(hp)
    factory = functools.partial(
        sac_networks.make_sac_networks, hidden_layer_sizes=tuple(hp.pop("hidden_layer_sizes"))
    )
    # the inference function brax builds, built here too: the points come before it returns
    normalize = brax_types.identity_observation_preprocessor
    if hp["normalize_observations"]:
        normalize = running_statistics.normalize
    network = factory(env.observation_size, env.action_size, preprocess_observations_fn=normalize)
    make_policy = sac_networks.make_inference_fn(network)
    head = math.ceil(hp["min_replay_size"] / hp["num_envs"]) * hp["num_envs"]
    points, per_point, steps = schedule(total, hp["num_envs"], max_points, head)
    with tempfile.TemporaryDirectory(prefix="brax_sac_") as folder:

        def progress(step: int, metrics: dict) -> None:
            curve.progress(step, metrics)
            path = Path(folder) / f"{step:012d}"
            if path.exists():  # not at step 0: brax checkpoints after each epoch only
                start = time.perf_counter()
                params = brax_checkpoint.load(path)
                curve.own_s += time.perf_counter() - start
                curve.evaluate(step, make_policy, params)

        _, params, _ = sac.train(
            environment=env,
            num_timesteps=steps,
            episode_length=length,
            num_evals=points + 1,
            deterministic_eval=True,
            network_factory=factory,
            seed=seed,
            progress_fn=progress,
            checkpoint_logdir=folder,
            **hp,
        )
    return hp["num_envs"] * per_point, params


def epoch_times(points: list[dict], steps_per_point: int) -> list[float]:
    """Each training epoch's seconds, from brax's steps/s at its points (step 0 has none)."""
    return [steps_per_point / p["training_sps"] for p in points if p.get("training_sps")]


def compile_estimate(epochs: list[float]) -> float | None:
    """Seconds of the first two epochs beyond a typical epoch's (the median of the later ones,
    else the fastest): brax compiles its epoch at the first call, and its PPO once more at the
    second (its first epoch starts from reset states; SAC's starts from the prefill's)."""
    if not epochs:
        return None
    typical = statistics.median(epochs[2:]) if len(epochs) > 2 else min(epochs)
    return sum(max(e - typical, 0.0) for e in epochs[:2])


def run_one(
    algorithm: str,
    policy: str,
    total: int,
    seed: int,
    hp: dict,
    episode_steps: int = 1000,
    early_stop: bool = True,
    max_points: int = 30,
    keep_policy: bool = False,
    on_point: Callable | None = None,
) -> dict:
    """One brax training run with our evaluation at each point: its curve and times.

    `keep_policy` adds "last_point" (step, make_policy, params, key of the last evaluation) and
    "final_params" (what brax's `train` returned), for checking the evaluation."""
    task = TaskConfig(episode_steps=episode_steps + 1)  # brax's wrapper owns the time limit
    env = BraxQuadruped(EnvConfig(policy=policy, early_stop=early_stop, task=task))
    curve = Curve(make_evaluator(policy, early_stop, episode_steps), seed, on_point)
    train = train_ppo if algorithm == "ppo" else train_sac
    start = time.perf_counter()
    steps_per_point, final_params = train(env, hp, total, seed, max_points, curve, episode_steps)
    brax_eval_s = sum(p.get("eval_epoch_eval_time", 0.0) for p in curve.points.values())
    wall = time.perf_counter() - start - curve.own_s - brax_eval_s
    steps = sorted(s for s, p in curve.points.items() if "eval_return" in p)
    points = [curve.points[s] for s in steps]
    epochs = epoch_times(points, steps_per_point)
    run = {
        "algorithm": algorithm,
        "policy": policy,
        "seed": seed,
        "early_stop": early_stop,
        "episode_steps": episode_steps,
        "eval_steps": steps,
        "eval_returns": [p["eval_return"] for p in points],
        "eval_episode_returns": [p["eval_returns"] for p in points],
        "brax_eval_returns": [p.get("eval_episode_reward") for p in points],
        "train_walltime": [p.get("training_walltime", 0.0) for p in points],
        "epoch_s": epochs,
        "wall_s": wall,
        "train_s": max((p.get("training_walltime", 0.0) for p in points), default=0.0),
        "compile_s": compile_estimate(epochs),
        "our_eval_s": curve.own_s,
        "brax_eval_s": brax_eval_s,
        "our_eval_first_call_s": curve.first_eval_s,
    }
    if keep_policy:
        run |= {"last_point": curve.last, "final_params": final_params}
    return run
