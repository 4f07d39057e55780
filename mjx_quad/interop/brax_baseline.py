"""brax's own PPO and SAC on the MJX quadruped (`mjx_quad.interop.brax_env.BraxQuadruped`),
scored as Table II scores our runs: rise step, highest reward and wall time.

The evaluation return is ours, not brax's metric. At every curve point the policy brax has at
that point is run through `mjx_quad.sim.rollout.evaluate`, exactly as the study evaluates TD3/DDPG
(`learn.loops.common.evaluate_and_record`): `EVAL_EPISODES` (TrainConfig.eval_episodes = 10) fresh
episodes in parallel, v_d ~ U(1, 5) m/s drawn anew at each evaluation, the deterministic policy
(brax's `make_policy(params, deterministic=True)`: tanh of the Gaussian's mean), up to
`--episode-steps` control steps (1000, 10 s), the run's cost function (early stop on a fall by
default), the return the sum of the rewards until the episode's own end (the ending step
counted). Rise step = first curve point whose seed-mean return reaches `curves.RISE_LEVEL` (700);
highest reward = maximum of the seed-mean curve (`mjx_quad.run.curves`).

brax's own `eval/episode_reward` (its `Evaluator` with `deterministic_eval=True`,
`num_eval_envs`, `episode_length` equal to ours) is recorded beside it as a cross-check: it sums
the same rewards until the first `done` of each env, so it is the same quantity over other v_d
draws (brax's keys) and, by default, the same number of episodes; it does not replace ours.

Per-point params: PPO hands them to `policy_params_fn`; brax 0.14's SAC has no such callback, so
it writes each point's params with its `checkpoint_logdir` and `progress_fn` loads them.

Time limits: brax's `EpisodeWrapper` ends training episodes at `episode_length` and marks them
truncated only when the inner env has not ended them itself, so the inner env is built with one
step more (brax owns the time limit and sees time-outs as truncations, not as failures); our
evaluation env keeps `--episode-steps`.

Times: `wall_s` is the whole `train` call less the run time of our evaluations and of brax's
(setup, compiles and training remain); `train_s` brax's `training/walltime` (its training epochs,
for SAC also the replay prefill); `compile_s` the first two epochs' time beyond a typical
epoch's (brax compiles its epoch at the first call, and PPO's once more at the second: its first
epoch starts from reset states); `rise_time_s` brax's training time at the rise point less
`compile_s`.

    python benchmarks/brax_baselines.py --algorithms ppo,sac --policies direct,structured \
        --total-steps 3e5 --seeds 1 --out results/brax_baselines.json
"""

import argparse
import ast
import sys
from collections.abc import Sequence
from importlib import metadata

import jax
import numpy as np

from mjx_quad.errors import exit_bad_input, exit_unless_path_kind
from mjx_quad.interop.brax_training import EVAL_EPISODES, run_one
from mjx_quad.learn.config import TrainConfig
from mjx_quad.run import curves
from mjx_quad.run.compilation_cache import follow_environment
from mjx_quad.run.measuring import environment_info, write_json
from mjx_quad.sim import policies as sim_policies
from mjx_quad.sim.env import TaskConfig

ALGORITHMS = ("ppo", "sac")
POLICIES = tuple(sim_policies.POLICIES)  # every policy of the registry
BRAX_BUDGET = 5_000_000  # from this many env steps on, PPO takes brax's own locomotion settings

# brax's PPO locomotion settings (its training notebook's Ant: 50M steps, 4096 envs)
PPO_BRAX = {
    "num_envs": 4096,
    "batch_size": 2048,
    "unroll_length": 5,
    "num_minibatches": 32,
    "num_updates_per_batch": 4,
    "learning_rate": 3e-4,
    "entropy_cost": 1e-2,
    "discounting": 0.97,
    "reward_scaling": 10.0,
    "normalize_observations": True,
    "policy_hidden_layer_sizes": (32, 32, 32, 32),  # brax's make_ppo_networks defaults
    "value_hidden_layer_sizes": (256, 256, 256, 256, 256),
    "run_evals": True,  # brax's own evaluator too (the cross-check column)
    "num_eval_envs": EVAL_EPISODES,
}
# the same, with the batch scaled down 64x (32 x 5 x 32 = 5120 env steps per update round, the
# study's 5000-step grid) and 128 envs, so that 3e5 steps make ~60 update rounds
PPO_SCALED = PPO_BRAX | {"num_envs": 128, "batch_size": 32}
# SAC as close to the paper's TD3 (Table III; our TD3 defaults) as the two map: its learning
# rate, discount, soft update, minibatch and (400, 300) networks, its 10 000 warm-up steps (brax
# fills the buffer with its initial stochastic policy, not uniform actions), a 3e5 replay, raw
# observations, one update per env step (20 envs, the study's GPU TD3, x 20 updates per step).
# SAC's entropy temperature is tuned by brax (nothing in TD3 maps to it).
SAC_TD3_LIKE = {
    "num_envs": 20,
    "grad_updates_per_step": 20,
    "batch_size": 100,
    "learning_rate": 1e-3,
    "discounting": 0.99,
    "tau": 0.005,
    "reward_scaling": 1.0,
    "normalize_observations": False,
    "hidden_layer_sizes": (400, 300),
    "min_replay_size": TrainConfig.random_steps,
    "max_replay_size": TrainConfig.buffer_size,
    "num_eval_envs": EVAL_EPISODES,
}


def parser() -> argparse.ArgumentParser:
    """The flags."""
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--algorithms", default="ppo,sac", help="comma list of ppo, sac")
    p.add_argument("--policies", default="direct,structured", help="comma list of action spaces")
    p.add_argument("--total-steps", type=float, default=3e5, help="env steps per run")
    p.add_argument("--seeds", type=int, default=1, help="seeds per algorithm and policy")
    p.add_argument("--seed", type=int, default=0, help="first seed")
    p.add_argument("--points", type=int, default=30, help="most curve points per run")
    p.add_argument(
        "--episode-steps", type=int, default=TaskConfig().episode_steps, help="evaluation length"
    )
    p.add_argument("--no-early-stop", action="store_true", help="the paper's first cost function")
    p.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="ALGO.KEY=VALUE",
        help="override a hyperparameter, e.g. ppo.num_envs=256 (repeatable; VALUE as Python)",
    )
    p.add_argument("--out", default="results/brax_baselines.json", help="JSON results file")
    return p


def check_args(args: argparse.Namespace) -> None:
    """One sentence and exit code 2 for a bad flag."""
    bad_algorithms = set(args.algorithms.split(",")) - set(ALGORITHMS)
    bad_policies = set(args.policies.split(",")) - set(POLICIES)
    if bad_algorithms:
        exit_bad_input(f"unknown algorithm {sorted(bad_algorithms)[0]!r}: choose ppo or sac")
    if bad_policies:
        exit_bad_input(f"unknown policy {sorted(bad_policies)[0]!r}: choose {', '.join(POLICIES)}")
    if args.seeds < 1 or args.points < 1 or args.total_steps < 1:
        exit_bad_input("--seeds, --points and --total-steps must be positive")
    for item in args.set:
        if "=" not in item or item.split(".", 1)[0] not in ALGORITHMS:
            exit_bad_input(f"--set {item!r}: write ALGO.KEY=VALUE with ALGO ppo or sac")


def hyperparameters(algorithm: str, total_steps: int, overrides: Sequence[str] = ()) -> dict:
    """The named defaults of `algorithm` at this budget, with `--set` overrides applied."""
    if algorithm == "ppo":
        hp = dict(PPO_BRAX if total_steps >= BRAX_BUDGET else PPO_SCALED)
    else:
        hp = dict(SAC_TD3_LIKE)
    for item in overrides:
        key, value = item.split("=", 1)
        name, field = key.split(".", 1)
        if name == algorithm:
            try:
                hp[field] = ast.literal_eval(value)  # a number, tuple or bool
            except (ValueError, SyntaxError):
                hp[field] = value
    return hp


def summarize(runs: list[dict]) -> dict:
    """Table II's figures over the seeds of one algorithm and policy."""
    steps = np.array(runs[0]["eval_steps"], float)
    n = min(len(r["eval_returns"]) for r in runs)
    returns = np.array([r["eval_returns"][:n] for r in runs], float)
    rise = curves.rise_step(steps[:n], returns)
    rise_time = None
    if rise is not None:
        i = int(np.nonzero(steps == rise)[0][0])
        rise_time = float(np.mean([r["train_walltime"][i] - (r["compile_s"] or 0) for r in runs]))
    return {
        "algorithm": runs[0]["algorithm"],
        "policy": runs[0]["policy"],
        "seeds": len(runs),
        "steps": int(steps[n - 1]),
        "rise_step": rise,
        "rise_steps_per_seed": [curves.rise_step(steps[:n], r) for r in returns],
        "rise_time_s": rise_time,
        "highest_reward": curves.highest_reward(returns),
        "final_return": float(returns[:, -1].mean()),
        "wall_s": float(np.mean([r["wall_s"] for r in runs])),
        "train_s": float(np.mean([r["train_s"] for r in runs])),
        "compile_s": float(np.mean([r["compile_s"] or 0.0 for r in runs])),
    }


def table(rows: list[dict], device: str) -> str:
    """The short table printed last."""
    lines = [
        "| algorithm | policy | steps | rise step | highest reward | wall s (compile, train) "
        "| device |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        rise = "—" if r["rise_step"] is None else f"{r['rise_step']:.3g}"
        lines.append(
            f"| {r['algorithm']} | {r['policy']} | {r['steps']:.3g} | {rise} | "
            f"{r['highest_reward']:.1f} | {r['wall_s']:.1f} ({r['compile_s']:.1f}, "
            f"{r['train_s']:.1f}) | {device} |"
        )
    return "\n".join(lines)


def meta(args: argparse.Namespace, total: int) -> dict:
    """What the JSON records beside the runs: command, device, protocol, versions."""
    return {
        "command": " ".join(sys.argv),
        "device": jax.devices()[0].device_kind,
        "total_steps": total,
        "early_stop": not args.no_early_stop,
        "eval_episodes": EVAL_EPISODES,
        "episode_steps": args.episode_steps,
        "brax": metadata.version("brax"),
        "environment": environment_info(),
    }


def run_seeds(args: argparse.Namespace, algorithm: str, policy: str, hp: dict, results: dict):
    """Every seed of one algorithm and policy, the JSON rewritten after each point and run."""
    runs = []
    for seed in range(args.seed, args.seed + args.seeds):

        def partial(points: dict, name: str = f"{algorithm} {policy} seed {seed}") -> None:
            # what a run cut off by a time limit leaves: its points so far
            write_json(results | {"partial_run": {"run": name, "points": points}}, args.out)

        run = run_one(
            algorithm,
            policy,
            int(args.total_steps),
            seed,
            hp,
            args.episode_steps,
            not args.no_early_stop,
            args.points,
            on_point=partial,
        )
        runs.append(run)
        results["runs"].append(run)
        print(
            f"{algorithm} {policy} seed {seed}: {len(run['eval_steps'])} points, last "
            f"{run['eval_returns'][-1]:.1f} at {run['eval_steps'][-1]}, wall "
            f"{run['wall_s']:.1f} s (compile {run['compile_s']:.1f})",
            flush=True,
        )
        write_json(results, args.out)
    results["table"].append(summarize(runs))
    write_json(results, args.out)


def main(argv: Sequence[str] | None = None) -> None:
    """Train every algorithm x policy x seed, write the JSON, print the table."""
    args = parser().parse_args(argv)
    exit_unless_path_kind("--out", args.out, "file")
    check_args(args)
    follow_environment()
    total = int(args.total_steps)
    results = {"meta": meta(args, total), "hyperparameters": {}, "runs": [], "table": []}
    for algorithm in args.algorithms.split(","):
        hp = hyperparameters(algorithm, total, args.set)
        results["hyperparameters"][algorithm] = hp
        for policy in args.policies.split(","):
            run_seeds(args, algorithm, policy, hp, results)
    print(table(results["table"], results["meta"]["device"]))
