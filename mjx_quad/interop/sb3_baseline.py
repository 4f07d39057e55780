"""Stable-Baselines3's TD3 on the Gymnasium env beside the package's TD3, on the CPU.

For each policy (direct, structured) it trains, in one process and one after the other:

- ours: the package's TD3 as the study trains it (`mjx_quad.analysis.study.compile_program`, one env
  per run, the chosen cost function), compile timed apart from the run as
  `benchmarks/train_throughput.py` does; the run is its chunk loop (`mjx_quad.run.chunk_loop`), a
  noise-free evaluation of `eval_episodes` episodes at the end of every `--eval-every` env steps;
- SB3: `stable_baselines3.TD3` on `gymnasium.make("mjx_quad/PlanarQuadruped-v0", policy=...)`
  (native MuJoCo), with the hyperparameters of the package's own TD3 config (`sb3_arguments`
  maps each one; `SB3_CANNOT_EXPRESS` says what it cannot match), learning in chunks of
  `--eval-every` env steps, each followed by the same evaluation on a separate env instance:
  the deterministic actor (no exploration noise), `eval_episodes` episodes, each with a fresh
  v_d ~ U(v_min, v_max) as ours draws them (from a seeded numpy generator, not ours' JAX keys).

Rise step (first evaluation whose seed-mean return reaches 700) and highest reward come from
`mjx_quad.run.curves`, per-seed rise steps with `mjx_quad.analysis.seed_statistics`. Wall time
per 1e5 env steps is the run's (evaluations included, both frameworks) and, apart, its learning
phase's (the chunks after the `random_steps` of uniform actions, where every step also updates).

    python benchmarks/sb3_td3.py --policies structured --total-steps 2e4 --eval-every 1e4
    python benchmarks/sb3_td3.py --total-steps 1e5 --eval-every 1e4      # both policies

Needs `pip install -e ".[baselines]"` (and, on a CPU machine, `pip install torch==2.13.0`
first, the CPU build); without SB3 it exits with code 2. Full results go to `--out` (JSON:
curves, hyperparameters, versions, host); a table is printed last.
"""

import argparse
import dataclasses
import platform
from collections.abc import Sequence
from types import ModuleType

import numpy as np

from mjx_quad.analysis import seed_statistics
from mjx_quad.errors import exit_bad_input, exit_unless_path_kind
from mjx_quad.interop.sb3_runs import SB3_CANNOT_EXPRESS, import_sb3, run_sb3, sb3_arguments
from mjx_quad.learn.algorithms import algorithm_spec
from mjx_quad.learn.config import TrainConfig
from mjx_quad.run import curves

TD3_POLICIES = algorithm_spec("td3").policies
FRAMEWORKS = ("ours", "sb3")
PER = 100_000  # env steps that the timings are given per


def parse_args(argv: Sequence[str] | None = None) -> argparse.Namespace:
    """The flags."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--policies", default=",".join(TD3_POLICIES), help="comma list of TD3 policies")
    p.add_argument("--total-steps", type=float, default=1e5, help="env steps per run")
    p.add_argument("--eval-every", type=float, default=1e4, help="env steps between evaluations")
    p.add_argument("--seeds", type=int, default=1, help="runs per policy and framework")
    p.add_argument("--seed", type=int, default=0, help="base seed (SB3 run i uses seed + i)")
    p.add_argument(
        "--cost-function",
        default="early_stop",
        choices=("early_stop", "no_early_stop"),
        help="the paper's cost function: end episodes on a fall, or not",
    )
    p.add_argument(
        "--torch-threads",
        type=int,
        default=1,
        help="torch intra-op threads for SB3 (default 1: its batch-100 updates gain ~10 %% from a "
        "second core on an idle 2-core host but run 3-4x slower when other jobs share it)",
    )
    p.add_argument("--skip-ours", action="store_true", help="train SB3 only, not the package")
    p.add_argument("--skip-sb3", action="store_true", help="train the package only, not SB3")
    p.add_argument("--out", default="results/sb3_td3.json", help="JSON file of full results")
    return p.parse_args(argv)


def check_args(args: argparse.Namespace) -> None:
    """One sentence and exit code 2 for a bad flag."""
    policies = args.policies.split(",")
    unknown = [p for p in policies if p not in TD3_POLICIES]
    if unknown:
        exit_bad_input(f"unknown TD3 policy {unknown[0]!r}: choose from {', '.join(TD3_POLICIES)}")
    total, every = args.total_steps, args.eval_every
    if every < 1 or total < every or total != int(total) or every != int(every):
        exit_bad_input("--eval-every and --total-steps must be whole, with 1 <= every <= total")
    if args.seeds < 1 or args.torch_threads < 1:
        exit_bad_input("--seeds and --torch-threads must be at least 1")
    if args.skip_ours and args.skip_sb3:
        exit_bad_input("--skip-ours and --skip-sb3 leave nothing to train")


def study_args(args: argparse.Namespace, policy: str) -> argparse.Namespace:
    """The study's flags for one policy at this benchmark's protocol (one env per run)."""
    from mjx_quad.analysis.study import parse_args as study_parse_args

    return study_parse_args(
        [
            *("--policies", policy, "--seeds", str(args.seeds), "--seed", str(args.seed)),
            *("--total-steps", str(int(args.total_steps)), "--num-envs", "1"),
            *("--eval-every", str(int(args.eval_every)), "--cost-functions", args.cost_function),
            *("--observations", "raw"),  # SB3's TD3 has no normalization inside
        ]
    )


def train_config(args: argparse.Namespace, policy: str) -> TrainConfig:
    """Ours' training config of one policy, as the study builds it."""
    from mjx_quad.analysis.study import train_config as study_train_config

    cfg = study_train_config(study_args(args, policy), policy)
    return dataclasses.replace(cfg, early_stop=args.cost_function == "early_stop")


def run_ours(args: argparse.Namespace, policy: str) -> dict:
    """Ours' runs of one policy (`--seeds` vmapped): compile, then the timed chunk loop."""
    import jax

    from mjx_quad.analysis.study import compile_program
    from mjx_quad.run.chunk_loop import run_chunks

    compiled = compile_program(study_args(args, policy), policy)
    training, state, chunk_end_s = compiled.training, compiled.state, []
    for end in run_chunks(training, compiled.chunk, state):
        state = end.state
        chunk_end_s.append(end.seconds)
        mean = float(jax.device_get(state.progress.eval_returns[:, end.index]).mean())
        print(f"ours {policy}: chunk {end.index + 1}, eval {mean:.1f}", flush=True)
    progress = jax.device_get(state.progress)
    return {
        "compile_s": compiled.compile_s,
        "eval_steps": progress.eval_steps[0].tolist(),
        "eval_returns": progress.eval_returns.tolist(),  # (seeds, points)
        "chunk_end_s": chunk_end_s,
        "nonfinite_events": progress.nonfinite_events.tolist(),
    }


def timings(chunk_end_s: Sequence[float], cfg: TrainConfig) -> dict:
    """Seconds of a run (evaluations included) and per `PER` env steps: the whole run, and its
    learning phase (the chunks after `random_steps`; None unless that is a multiple of
    `eval_every` below `total_steps`)."""
    total = chunk_end_s[-1]
    out = {"run_s": total, "s_per_1e5": total * PER / cfg.total_steps, "learning_s_per_1e5": None}
    k, rest = divmod(cfg.random_steps, cfg.eval_every)
    if rest == 0 and 0 < k < len(chunk_end_s):
        learning = chunk_end_s[-1] - chunk_end_s[k - 1]
        out["learning_s_per_1e5"] = learning * PER / (cfg.total_steps - cfg.random_steps)
    return out


def mean_timings(per_run: Sequence[dict]) -> dict:
    """The mean over runs of each timing (None where any run has none)."""
    keys = per_run[0]
    values = {k: [t[k] for t in per_run] for k in keys}
    return {k: None if None in v else float(np.mean(v)) for k, v in values.items()}


def summarize(record: dict) -> dict:
    """Rise step and highest reward of the seed-mean curve, and per-seed rise steps."""
    steps = np.array(record["eval_steps"])
    returns = np.array(record["eval_returns"], float)  # (seeds, points)
    per_seed = [curves.rise_step(steps, r) for r in returns]
    return {
        "rise_step": curves.rise_step(steps, returns),
        "highest_reward": curves.highest_reward(returns),
        "rise_step_per_seed": per_seed,
        "share_not_reached": seed_statistics.share_not_reached(per_seed),
    }


def sb3_record(sb3: ModuleType, args: argparse.Namespace, cfg: TrainConfig, hp: dict) -> dict:
    """`--seeds` SB3 runs of one policy, one after another, with their curves and timings."""
    runs = [run_sb3(sb3, cfg, hp, args.seed + i) for i in range(args.seeds)]
    timed = mean_timings([timings(r["chunk_end_s"], cfg) for r in runs])
    return {
        "policy": cfg.policy,
        "framework": "sb3",
        "eval_steps": runs[0]["eval_steps"],
        "eval_returns": [r["eval_returns"] for r in runs],
        "runs": runs,
        "compile_s": None,
        "eval_s": float(np.mean([r["eval_s"] for r in runs])),
        "hyperparameters": hp,
        **timed,
    }


def ours_record(args: argparse.Namespace, cfg: TrainConfig) -> dict:
    """Ours' runs of one policy (vmapped in one program: its timings are the program's)."""
    run = run_ours(args, cfg.policy)
    return {
        "policy": cfg.policy,
        "framework": "ours",
        "runs_in_program": args.seeds,
        **run,
        "config": dataclasses.asdict(cfg),
        **timings(run["chunk_end_s"], cfg),
    }


def versions(sb3: ModuleType | None) -> dict:
    """Versions of what each framework runs on, and the host's (from `measuring`)."""
    from mjx_quad.run.measuring import environment_info

    info = environment_info()
    if sb3 is not None:
        import gymnasium
        import torch

        info["versions"] |= {
            "stable_baselines3": sb3.__version__,
            "torch": torch.__version__,
            "gymnasium": gymnasium.__version__,
            "torch_threads": torch.get_num_threads(),
        }
    info["host"]["node"] = platform.node()
    return info


def _fmt(x: float | None, spec: str) -> str:
    return "—" if x is None else format(x, spec)


def table(results: dict) -> str:
    """The short table printed last."""
    lines = [
        "| policy | framework | steps | rise step | highest reward | s / 1e5 steps "
        "| s / 1e5 steps, learning phase | compile s |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in results["records"]:
        lines.append(
            f"| {r['policy']} | {r['framework']} | {r['eval_steps'][-1]} "
            f"| {_fmt(r['rise_step'], 'd')} | {r['highest_reward']:.1f} "
            f"| {r['s_per_1e5']:.0f} | {_fmt(r['learning_s_per_1e5'], '.0f')} "
            f"| {_fmt(r['compile_s'], '.1f')} |"
        )
    return "\n".join(lines)


def run(args: argparse.Namespace, sb3: ModuleType | None) -> dict:
    """Every policy, ours then SB3's; the JSON rewritten after each record."""
    from mjx_quad.run.measuring import write_json

    results = {
        "config": vars(args),
        "environment": versions(sb3),
        "sb3_cannot_express": SB3_CANNOT_EXPRESS,
        "records": [],
    }
    for policy in args.policies.split(","):
        cfg = train_config(args, policy)
        hp = sb3_arguments(cfg)
        results.setdefault("sb3_hyperparameters", {})[policy] = hp
        if not args.skip_ours:
            results["records"].append(ours_record(args, cfg))
            results["records"][-1] |= summarize(results["records"][-1])
            write_json(results, args.out)
        if sb3 is not None:
            results["records"].append(sb3_record(sb3, args, cfg, hp))
            results["records"][-1] |= summarize(results["records"][-1])
            write_json(results, args.out)
    return results


def main(argv: Sequence[str] | None = None) -> None:
    """Train, write the JSON, print the table."""
    args = parse_args(argv)
    exit_unless_path_kind("--out", args.out, "file")
    check_args(args)
    sb3 = None if args.skip_sb3 else import_sb3()
    if sb3 is not None:
        import torch

        torch.set_num_threads(args.torch_threads)
    from mjx_quad.run.compilation_cache import follow_environment

    follow_environment()
    results = run(args, sb3)
    print(table(results))
