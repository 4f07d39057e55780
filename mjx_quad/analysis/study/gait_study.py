"""A planner policy with each of the planner's gaits: which speeds each one reaches.

`--policy` is the highly structured policy (one-step DDPG) or the residual one (TD3: the planner's
parameters plus state-feedback corrections of its foot targets). For each gait of `--gaits`
(`planner.GAIT_NAMES`; "learned" puts the legs' phase offsets into the action), `--seeds` runs
with early stop train in one program, exactly as for Table II (`mjx_quad.analysis.study`). Then
every seed's best actor runs `SPEED_SECONDS` at each constant desired speed of `--speeds` (early
stop off, no push), and the disturbance test (COT, std of pitch). A seed reaches v_d when it never
falls there and its mean forward speed is within `REACH_TOLERANCE` of v_d.

Writes to `--out`: gaits.md (the table), gaits.json (per seed and speed), and one Table II folder
per gait (<out>/<gait>/: results.json, best_actors.npz, figures).

    python benchmarks/gaits.py --gaits trot,pace,bound,pronk,learned --seeds 32 --total-steps 3e5
    python benchmarks/gaits.py --policy residual --gaits trot --speeds 1,2,3,4,4.5,5
"""

import argparse
import dataclasses
import json
import time
from collections.abc import Sequence
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

from mjx_quad.analysis import evaluate
from mjx_quad.analysis.study import pipeline, protocol
from mjx_quad.errors import exit_bad_input, exit_unless_path_kind
from mjx_quad.learn.acting import policy_function
from mjx_quad.learn.config import TrainConfig
from mjx_quad.run.compilation_cache import follow_environment
from mjx_quad.run.measuring import environment_info, write_json
from mjx_quad.sim.controllers import planner
from mjx_quad.sim.env import ForceSchedule, QuadrupedEnv, VelocitySchedule
from mjx_quad.sim.policies import PLANNER_POLICIES

REACH_TOLERANCE = 0.1  # a speed is reached with the mean forward speed within 10 % of it
SPEED_SECONDS = 10.0  # length of each constant-speed run


def parse_args(argv: Sequence[str] | None = None) -> argparse.Namespace:
    """The gaits, the training budget and the speeds; bad values end in one sentence."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--policy", default="highly_structured", choices=PLANNER_POLICIES)
    p.add_argument("--gaits", default=",".join(planner.GAIT_NAMES), help="comma list of gaits")
    p.add_argument("--seeds", type=int, default=32, help="seeds per gait")
    p.add_argument("--total-steps", type=float, default=3e5, help="env steps per run")
    p.add_argument(
        "--num-envs",
        type=int,
        default=None,
        help="parallel envs per run (default: Table II's, one-step DDPG 10, TD3 1)",
    )
    p.add_argument("--eval-every", type=int, default=5000, help="env steps between evaluations")
    p.add_argument("--speeds", default="1,2,3,4,5", help="comma list of desired speeds (m/s)")
    p.add_argument("--seed", type=int, default=0, help="base PRNG seed")
    protocol.add_matmul_precision_argument(p)
    p.add_argument("--out", default="results/gaits", help="output folder")
    args = p.parse_args(argv)
    args.gaits = [g for g in args.gaits.split(",") if g]
    unknown = [g for g in args.gaits if g not in planner.GAIT_NAMES]
    if unknown or not args.gaits:
        exit_bad_input(f"--gaits must list gaits of {', '.join(planner.GAIT_NAMES)}")
    try:
        args.speeds = [float(v) for v in args.speeds.split(",") if v.strip()]
    except ValueError:
        exit_bad_input(f"--speeds must be a comma list of numbers, got {args.speeds!r}")
    if not args.speeds or min(args.speeds) <= 0:
        exit_bad_input("--speeds must list positive speeds")
    exit_unless_path_kind("--out", args.out)
    return args


def study_args(args: argparse.Namespace, gait: str) -> argparse.Namespace:
    """Table II's flags for one gait's early-stop runs, checked as the study checks them."""
    flags = [
        *("--policies", args.policy, "--gait", gait, "--cost-functions", "early_stop"),
        *("--seeds", str(args.seeds), "--total-steps", str(args.total_steps)),
        *("--eval-every", str(args.eval_every)),
        *("--seed", str(args.seed), "--matmul-precision", args.matmul_precision),
        *("--out", str(Path(args.out) / gait)),
    ]
    if args.num_envs is not None:
        flags += ["--num-envs", str(args.num_envs)]
    study = protocol.parse_args(flags)
    protocol.check_args(study)
    return study


def speed_runs(
    cfg: TrainConfig, actors: dict, speeds: Sequence[float], seconds: float = SPEED_SECONDS
) -> dict[str, np.ndarray]:
    """Every seed's actor at every constant speed for `seconds` from rest: (seeds, speeds) mean
    forward speed and fallen control steps."""
    env = QuadrupedEnv(dataclasses.replace(cfg.env, early_stop=False))
    policy = policy_function(cfg)
    steps = round(seconds / env.control_dt)
    still = ForceSchedule.none(env.nbody)

    def one(params, v_d):
        record = evaluate.rollout(env, policy, params, VelocitySchedule.constant(v_d), still, steps)
        return jnp.mean(record["forward_velocity"]), jnp.sum(record["fallen"])

    per_speed = jax.vmap(one, in_axes=(None, 0))
    speed, fallen = jax.jit(jax.vmap(per_speed, in_axes=(0, None)))(
        actors, jnp.asarray(speeds, jnp.float32)
    )
    return {"mean_speed": np.asarray(speed), "fallen_steps": np.asarray(fallen)}


def reached(runs: dict[str, np.ndarray], speeds: Sequence[float]) -> np.ndarray:
    """(seeds, speeds) bool: no fall and the mean speed within `REACH_TOLERANCE` of v_d."""
    v_d = np.asarray(speeds)[None, :]
    close = np.abs(runs["mean_speed"] - v_d) <= REACH_TOLERANCE * v_d
    return close & (runs["fallen_steps"] == 0)


def gait_row(gait: str, result: dict, runs: dict, speeds) -> dict:
    """One gait's line of the table (from its study result), with its per-seed values."""
    table = result["table"]["early_stop"]
    torso = result["evaluation"]["torso"]
    hits = reached(runs, speeds)
    return {
        "policy": result["policy"],
        "gait": gait,
        "seeds": len(table["highest_reward_per_seed"]),
        "highest_reward_iqm": table["highest_reward_iqm"],  # (IQM, 95 % interval low, high)
        "rise_steps_iqm": table["rise_steps_iqm"],
        "never_reached_share": table["never_reached_share"],
        "cot": torso["cot"]["mean"],
        "std_pitch": torso["std_pitch"]["mean"],
        "disturbance_falls": torso["falls"],
        "share_reaching": hits.mean(axis=0).tolist(),  # per speed of `speeds`
        "median_speed": np.median(runs["mean_speed"], axis=0).tolist(),
        "per_seed": {k: v.tolist() for k, v in runs.items()},
    }


def train_gait(args: argparse.Namespace, gait: str) -> dict:
    """One gait's study (trained, tabulated, evaluated, written as Table II's folder), then its
    best actors at the speeds; its row."""
    study = study_args(args, gait)
    out = Path(study.out)
    out.mkdir(parents=True, exist_ok=True)
    compiled = pipeline.compile_program(study, args.policy)
    start = time.perf_counter()
    result, actors = pipeline.study_program(study, compiled, 0.0)[args.policy]
    train_s = time.perf_counter() - start
    results = {"meta": pipeline.study_meta(study), "policies": {args.policy: result}}
    pipeline.save_actors({args.policy: actors}, out / "best_actors.npz")
    (out / "results.json").write_text(json.dumps(results))
    cfg = protocol.train_config(study, args.policy)
    runs = speed_runs(cfg, actors["early_stop"], args.speeds)
    row = gait_row(gait, result, runs, args.speeds)
    return row | {"compile_s": compiled.compile_s, "train_and_evaluate_s": train_s}


def _interval(x) -> str:
    return "—" if x is None else f"{x[0]:.3g} [{x[1]:.3g}–{x[2]:.3g}]"


def markdown(rows: list[dict], speeds: Sequence[float]) -> str:
    """The gait table: learning, the disturbance test's metrics and the share of seeds that
    reach each speed (median mean speed in brackets)."""
    head = ["policy", "gait", "seeds", "highest reward IQM", "rise steps IQM", "never 700", "COT"]
    head += ["std pitch", *(f"{v:g} m/s" for v in speeds)]
    lines = ["| " + " | ".join(head) + " |", "|---" * len(head) + "|"]
    for r in rows:
        cells = [r["policy"], r["gait"], str(r["seeds"]), _interval(r["highest_reward_iqm"])]
        # a seed that never reaches 700 counts at the budget: with none reaching it, no figure
        rise = "—" if r["never_reached_share"] == 1.0 else _interval(r["rise_steps_iqm"])
        cells += [rise, f"{r['never_reached_share']:.0%}"]
        cells += [f"{r['cot']:.3g}" if r["cot"] is not None else "n/a", f"{r['std_pitch']:.3g}"]
        cells += [
            f"{share:.0%} ({speed:.2f})"
            for share, speed in zip(r["share_reaching"], r["median_speed"], strict=True)
        ]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> None:
    """Train every gait in turn, then write the table and the JSON."""
    args = parse_args(argv)
    follow_environment()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    meta = {"device": jax.devices()[0].device_kind, "environment": environment_info()}
    for gait in args.gaits:
        rows.append(train_gait(args, gait))
        print(f"{gait}: highest reward IQM {_interval(rows[-1]['highest_reward_iqm'])}", flush=True)
        write_json({"meta": meta, "speeds": args.speeds, "gaits": rows}, out / "gaits.json")
    (out / "gaits.md").write_text(markdown(rows, args.speeds) + "\n")
    print(markdown(rows, args.speeds))
