"""Planner policies side by side (the residual policy beside the highly structured one): what each
learns, the speeds it reaches, the pulls it survives and its cost of transport, every figure with
its 95 % interval over seeds.

Reads the folders that `benchmarks/gaits.py --policy <p> --gaits <gait>` wrote, after
`benchmarks/push_sweep.py --study <folder>/<gait>` swept each one's best actors:

- highest reward and steps to 700: per-seed IQM (the study's table; a seed that never reached 700
  counts at the budget, so its interval is a lower bound);
- each desired speed of the gait study: the share of seeds reaching it (no fall, mean speed
  within 10 %) and the median mean speed;
- each push of `--held` seconds: the share of seeds surviving it, per direction and magnitude;
- the disturbance test's COT: per-seed IQM.

    python benchmarks/planner_comparison.py results/planner_highly_structured \
        results/planner_residual
"""

import argparse
import json
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from mjx_quad.analysis import seed_statistics
from mjx_quad.analysis.study.gait_study import reached
from mjx_quad.errors import exit_bad_input, exit_unless_path_kind
from mjx_quad.run.measuring import write_json

RISE_LEVEL = 700


def load_policy_folder(folder: str | Path, gait: str = "trot") -> dict:
    """One gait study's folder: its policy, per-seed learning, speeds, push survival and COT.
    A missing file ends in one sentence that names it."""
    folder = Path(folder)
    paths = {
        "gaits": folder / "gaits.json",
        "study": folder / gait / "results.json",
        "push": folder / gait / "push_sweep.json",
    }
    for name, path in paths.items():
        if not path.is_file():
            exit_bad_input(f"{path} is missing: run {_producer(name, folder, gait)} first")
    gaits = json.loads(paths["gaits"].read_text())
    row = next((r for r in gaits["gaits"] if r["gait"] == gait), None)
    if row is None:
        exit_bad_input(f"{paths['gaits']} has no {gait!r} row")
    (policy, result), *_ = json.loads(paths["study"].read_text())["policies"].items()
    table = result["table"]["early_stop"]
    push = json.loads(paths["push"].read_text())
    cases = push["policies"][policy]["summary"]["cases"]
    return {
        "policy": policy,
        "gait": gait,
        "budget": int(result["config"]["total_steps"]),
        "highest_reward": table["highest_reward_per_seed"],
        "rise_steps": table["rise_steps_per_seed"],
        "speeds": gaits["speeds"],
        "speed_runs": {k: np.asarray(v) for k, v in row["per_seed"].items()},  # seeds, speeds
        "push_config": push["config"],
        "survival": cases["survival"],  # directions, durations, magnitudes, (share, low, high)
        "cot": [s["cot"] for s in result["evaluation"]["torso"]["per_seed"]],
    }


def _producer(name: str, folder: Path, gait: str) -> str:
    if name == "push":
        return f"benchmarks/push_sweep.py --study {folder / gait}"
    return f"benchmarks/gaits.py --gaits {gait} --out {folder}"


def measures(loaded: dict, held: float) -> list[tuple[str, tuple[float, float, float], str]]:
    """(name, (value, low, high), unit) of every row for one policy."""
    rise = seed_statistics.rise_steps_for_statistics(loaded["rise_steps"], loaded["budget"])
    rows = [
        ("highest reward, per-seed IQM", seed_statistics.interval(loaded["highest_reward"]), ""),
        (f"env steps to {RISE_LEVEL}, per-seed IQM", seed_statistics.interval(rise), "steps"),
    ]
    hits = reached(loaded["speed_runs"], loaded["speeds"])
    for k, v_d in enumerate(loaded["speeds"]):
        rows.append((f"reaches {v_d:g} m/s", seed_statistics.share_interval(hits[:, k]), "share"))
        median = float(np.median(loaded["speed_runs"]["mean_speed"][:, k]))
        rows.append((f"median speed at v_d = {v_d:g} m/s", (median, median, median), "m/s"))
    config = loaded["push_config"]
    if held not in config["durations"]:
        exit_bad_input(f"the push sweep held no push {held:g} s (it held {config['durations']})")
    d = config["durations"].index(held)
    for a, direction in enumerate(config["directions"]):
        for m, magnitude in enumerate(config["magnitudes"]):
            name = f"survives {magnitude:g} N {direction}, {held:g} s"
            rows.append((name, tuple(loaded["survival"][a][d][m]), "share"))
    rows.append(("COT, per-seed IQM", seed_statistics.interval(loaded["cot"]), ""))
    return rows


def _cell(value: tuple[float, float, float], unit: str) -> str:
    v, low, high = value
    if unit == "share":
        return f"{v:.0%} [{low:.0%}–{high:.0%}]"
    if unit == "m/s":
        return f"{v:.2f}"
    return f"{v:.3g} [{low:.3g}–{high:.3g}]"


def markdown(policies: list[dict], columns: list[list]) -> str:
    """One row per measure, one column per policy (`columns`: each policy's `measures`)."""
    head = ["measure", *(f"{p['policy']} ({len(p['highest_reward'])} seeds)" for p in policies)]
    lines = ["| " + " | ".join(head) + " |", "|---" * len(head) + "|"]
    for k, (name, _, unit) in enumerate(columns[0]):
        lines.append("| " + " | ".join([name, *(_cell(c[k][1], unit) for c in columns)]) + " |")
    return "\n".join(lines)


def parse_args(argv: Sequence[str] | None = None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("folders", nargs="+", help="gait study folders, one per policy")
    p.add_argument("--gait", default="trot", help="the gait compared")
    p.add_argument("--held", type=float, default=1.0, help="push duration compared (s)")
    p.add_argument("--out", default="", help="JSON of the rows (default: none)")
    args = p.parse_args(argv)
    for folder in args.folders:
        exit_unless_path_kind("", folder, "folder")
    if args.out:
        exit_unless_path_kind("--out", args.out, "file")
    return args


def main(argv: Sequence[str] | None = None) -> None:
    """Print the side-by-side table (and write its rows as JSON with --out)."""
    args = parse_args(argv)
    policies = [load_policy_folder(f, args.gait) for f in args.folders]
    if any(p["speeds"] != policies[0]["speeds"] for p in policies):
        exit_bad_input("the gait studies ran different --speeds, so their rows do not line up")
    columns = [measures(p, args.held) for p in policies]
    if args.out:
        rows = {p["policy"]: c for p, c in zip(policies, columns, strict=True)}
        write_json({"folders": args.folders, "gait": args.gait, "rows": rows}, Path(args.out))
    print(markdown(policies, columns))
