"""Push robustness sweep of a study's best actors (`mjx_quad.analysis.push_recovery`): survival rate
and recovery time vs push magnitude, duration and direction, with 95 % intervals over seeds.

Reads a folder written by `python benchmarks/rise_steps.py` (results.json, best_actors.npz),
sweeps each policy's early-stop seeds (the other cost function's where only that one was trained,
as the study's own evaluation does), and writes push_sweep.json and push_sweep.png.

    python benchmarks/push_sweep.py --study results/rise_steps
    python benchmarks/push_sweep.py --study results/rise_steps --magnitudes 10,50,100
"""

import argparse
import dataclasses
import json
import time
from collections.abc import Sequence
from pathlib import Path

import jax
import numpy as np

from mjx_quad.analysis import push_recovery
from mjx_quad.analysis.study.pipeline import load_actors
from mjx_quad.errors import ConfigError, check_path_kind, exit_bad_input
from mjx_quad.learn.acting import policy_function
from mjx_quad.learn.config import TrainConfig
from mjx_quad.run.cli_config import from_yaml
from mjx_quad.run.compilation_cache import follow_environment
from mjx_quad.run.measuring import write_json

DEFAULTS = push_recovery.PushSweepConfig()
COST_FUNCTIONS = ("early_stop", "no_early_stop")  # the study's names, in order of preference


def _numbers(text: str) -> tuple[float, ...]:
    return tuple(float(v) for v in text.split(",") if v.strip())


def parse_args(argv: Sequence[str] | None = None) -> argparse.Namespace:
    """The study folder, the output folder and every field of `PushSweepConfig`."""
    join = lambda values: ",".join(f"{v:g}" for v in values)  # noqa: E731
    p = argparse.ArgumentParser(description=" ".join(__doc__.split("\n\n")[0].split()))
    p.add_argument("--study", required=True, help="folder written by benchmarks/rise_steps.py")
    p.add_argument("--out", default=None, help="output folder (default: the study folder)")
    p.add_argument("--magnitudes", default=join(DEFAULTS.magnitudes), help="comma list of N")
    p.add_argument("--durations", default=join(DEFAULTS.durations), help="comma list of s")
    p.add_argument("--directions", default=",".join(DEFAULTS.directions))
    p.add_argument("--push-start", type=float, default=DEFAULTS.push_start, help="s")
    p.add_argument("--seconds", type=float, default=DEFAULTS.seconds, help="length of each run")
    p.add_argument("--velocity", type=float, default=DEFAULTS.velocity, help="v_d (m/s)")
    p.add_argument("--tolerance", type=float, default=DEFAULTS.tolerance, help="share of v_d")
    p.add_argument("--smoothing", type=float, default=DEFAULTS.smoothing_seconds, help="s")
    p.add_argument("--bodies", default=DEFAULTS.bodies, choices=("torso", "all"))
    return p.parse_args(argv)


def sweep_config(args: argparse.Namespace) -> push_recovery.PushSweepConfig:
    """The sweep the flags ask for; bad values end in one sentence and exit code 2."""
    try:
        magnitudes, durations = _numbers(args.magnitudes), _numbers(args.durations)
    except ValueError:
        exit_bad_input("--magnitudes and --durations must be comma lists of numbers")
    config = push_recovery.PushSweepConfig(
        magnitudes=magnitudes,
        durations=durations,
        directions=tuple(d.strip() for d in args.directions.split(",") if d.strip()),
        push_start=args.push_start,
        seconds=args.seconds,
        velocity=args.velocity,
        tolerance=args.tolerance,
        smoothing_seconds=args.smoothing,
        bodies=args.bodies,
    )
    if (problem := config.problem()) is not None:
        exit_bad_input(problem)
    return config


def read_study(folder: Path) -> tuple[dict, dict]:
    """results.json's policies and their actors; a missing or unreadable file is a ConfigError."""
    if not folder.is_dir():
        raise ConfigError(f"--study {folder} is not a folder")
    results_path, actors_path = folder / "results.json", folder / "best_actors.npz"
    if not results_path.is_file():
        raise ConfigError(f"{results_path} not found: run benchmarks/rise_steps.py --out {folder}")
    try:
        policies = json.loads(results_path.read_text())["policies"]
    except (ValueError, KeyError, TypeError):
        raise ConfigError(f"{results_path} is not a study's results.json") from None
    if not actors_path.is_file():
        raise ConfigError(f"{actors_path} not found: the study saved no actors")
    actors = load_actors(actors_path)
    if not policies:
        raise ConfigError(f"{results_path} holds no policy")
    return policies, actors


def trained_actors(
    result: dict, actors: dict, costs: Sequence[str] = COST_FUNCTIONS
) -> tuple[TrainConfig, str, dict]:
    """One policy's run config, and the cost function (the first of `costs` it trained and saved
    actors of) with those stacked best actors; a ConfigError where results.json lacks them."""
    try:
        policy, trained, settings = result["policy"], result["runs"], json.dumps(result["config"])
    except (KeyError, TypeError):
        raise ConfigError("results.json has a policy without its config and runs") from None
    cost = next((c for c in costs if c in trained and c in actors), None)
    if cost is None:
        raise ConfigError(f"best_actors.npz holds no actors of {policy}'s study runs")
    return from_yaml(settings), cost, actors[cost]


def sweep_policy(result: dict, actors: dict, config: push_recovery.PushSweepConfig) -> dict:
    """One policy's sweep: its summary (arrays) and what the JSON records about the run."""
    cfg, cost, params = trained_actors(result, actors)
    start = time.perf_counter()
    runs = push_recovery.run_sweep(cfg.env, policy_function(cfg), params, config)
    seconds = time.perf_counter() - start
    return {
        "trained_with": cost,
        "seconds": seconds,
        "summary": push_recovery.summarize(runs, config),
    }


def _json(x):
    """Arrays as lists, non-finite numbers (never recovered) as null."""
    if isinstance(x, dict):
        return {k: _json(v) for k, v in x.items()}
    x = np.asarray(x)
    if x.dtype.kind == "f":
        return np.where(np.isfinite(x), x.astype(float), None).tolist()
    return x.tolist()


def _cell(summary: dict, index: tuple[int, int, int]) -> str:
    """'survived/seeds recovery-IQM' of one case, with the seeds that never recovered."""
    cases, seeds = summary["cases"], summary["seeds"]
    alive = int(np.sum(cases["survived_per_seed"][index]))
    iqm, never = cases["recovery_time"][index][0], int(cases["never_recovered"][index])
    if never == seeds:
        return f"{alive}/{seeds} never"
    return f"{alive}/{seeds} ≥{iqm:.2f} ({never} never)" if never else f"{alive}/{seeds} {iqm:.2f}"


def table(swept: dict, config: push_recovery.PushSweepConfig) -> list[str]:
    """Rows (policy, direction, duration) x columns magnitude, `_cell` in each."""
    magnitudes = " | ".join(f"{m:g} N" for m in config.magnitudes)
    lines = [
        f"| policy | direction | held (s) | {magnitudes} |",
        "|---|---|---|" + "---|" * len(config.magnitudes),
    ]
    for policy, out in swept.items():
        for a, direction in enumerate(config.directions):
            for d, duration in enumerate(config.durations):
                cells = [_cell(out["summary"], (a, d, m)) for m in range(len(config.magnitudes))]
                lines.append(f"| {policy} | {direction} | {duration:g} | {' | '.join(cells)} |")
    return lines


def baseline_line(policy: str, out: dict, config: push_recovery.PushSweepConfig) -> str:
    """What the unpushed runs say: survival, and each seed's time from `push_start` until its
    speed stays in band (a policy that never settles there has no meaningful recovery time)."""
    base = out["summary"]["baseline"]
    times = ", ".join("never" if np.isinf(t) else f"{t:.2f}" for t in base["recovery_time"])
    return (
        f"{policy} ({out['trained_with']} seeds, swept in {out['seconds']:.1f} s): unpushed, "
        f"{int(base['survived'].sum())}/{len(base['survived'])} survive; in band (v_d "
        f"{config.velocity:g} m/s ± {config.tolerance:.0%}) to the end from "
        f"{config.push_start:g} s + [{times}] s"
    )


def main(argv: Sequence[str] | None = None) -> None:
    args = parse_args(argv)
    config = sweep_config(args)
    follow_environment()
    study = Path(args.study)
    out = Path(args.out) if args.out else study
    try:
        if args.out:
            check_path_kind("--out", out)
        policies, actors = read_study(study)
        swept = {p: sweep_policy(r, actors.get(p, {}), config) for p, r in policies.items()}
    except ConfigError as err:
        exit_bad_input(err)
    out.mkdir(parents=True, exist_ok=True)
    record = {
        "study": str(study),
        "device": str(jax.devices()[0]),
        "config": dataclasses.asdict(config),
        # every case array is [direction][duration][magnitude], then (statistic, low, high) or
        # one value per seed; null: never recovered
        "layout": "cases[name][direction][duration][magnitude]",
        "policies": {p: {k: _json(v) for k, v in s.items()} for p, s in swept.items()},
    }
    write_json(record, out / "push_sweep.json")
    push_recovery.figure(
        {p: s["summary"] for p, s in swept.items()}, config, out / "push_sweep.png"
    )
    print(f"full results in {out / 'push_sweep.json'}, figure {out / 'push_sweep.png'}")
    for policy, out in swept.items():
        print(baseline_line(policy, out, config))
    print(
        "cells: seeds that survived / seeds, then the IQM recovery time (s) after the push ends "
        "(≥ with k never: k seeds never recovered, counted at the run's end)"
    )
    print("\n".join(table(swept, config)))
