"""Many seeds, several study folders: each policy's rise steps and highest reward as
distributions over seeds, their performance profiles, and the paper's claims tested against
95 % bootstrap intervals (`mjx_quad.analysis.seed_statistics`).

The claims, from the paper's Table II (five seeds): the highly structured policy reaches 700 in
about 1/3 of the structured policy's env steps and about 1/4 of the direct's (0.6e5 against
1.8e5 and 2.6e5), and the highest rewards order structured > highly structured > direct (867.5,
832.1, 821.2). A ratio claim holds where the interval of the ratio of interquartile means holds
the claimed value; an order holds where the interval of the reward ratio lies wholly on its side
of 1.

A seed that never reaches 700 is counted at its run's budget, a lower bound on its rise step: a
ratio whose denominator policy has such seeds is an upper bound on the true ratio (and a lower
bound where the numerator has them); the table says which.
"""

import argparse
import dataclasses
from collections.abc import Sequence
from pathlib import Path

import matplotlib
import numpy as np

from mjx_quad.analysis import seed_statistics
from mjx_quad.analysis.study.protocol import COST_FUNCTIONS, POLICIES
from mjx_quad.analysis.study.table import PAPER, load_results
from mjx_quad.errors import check_path_kind, exit_bad_input
from mjx_quad.run.measuring import write_json

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

# (faster policy, slower policy, the paper's ratio of their rise steps, the words for it)
RISE_CLAIMS = (
    ("highly_structured", "structured", 1 / 3, "about 1/3"),
    ("highly_structured", "direct", 1 / 4, "about 1/4"),
)
REWARD_ORDER = ("structured", "highly_structured", "direct")  # the paper's, highest first
PROFILE_POINTS = 61


@dataclasses.dataclass(frozen=True)
class PolicySeeds:
    """One policy's seeds under one cost function."""

    policy: str
    rise_steps: tuple[int | None, ...]  # each seed's first evaluation step >= 700 (None: never)
    highest_reward: tuple[float, ...]  # each seed's highest evaluation return
    rise_iqm: tuple[float, float, float]  # rise steps' IQM and 95 % interval (the study table's)
    highest_iqm: tuple[float, float, float]  # highest reward's IQM and 95 % interval (same)
    budget: int  # env steps per run (a seed that never rose is counted here)
    device: str  # the card (or CPU) that trained them
    source: str  # the results.json they come from

    @property
    def rise_for_statistics(self) -> np.ndarray:
        """Rise steps with the seeds that never rose counted at the budget."""
        return seed_statistics.rise_steps_for_statistics(self.rise_steps, self.budget)

    @property
    def never_reached(self) -> int:
        return sum(r is None for r in self.rise_steps)


def load(folders: Sequence[str | Path], cost_function: str = "early_stop") -> dict:
    """Policy name -> `PolicySeeds` from the results.json of each study folder, in the study's
    policy order; a policy in two folders, or a folder without that cost function, ends in a
    ValueError naming it."""
    found = {}
    for folder in map(Path, folders):
        path = folder / "results.json"
        if not path.is_file():
            raise ValueError(f"{path} not found: pass folders written by benchmarks/rise_steps.py")
        results = load_results([str(path)])
        for name, result in results["policies"].items():
            if name in found:
                raise ValueError(f"policy {name} is in both {found[name].source} and {path}")
            table = result["table"].get(cost_function)
            if table is None:
                raise ValueError(f"{path} has no {cost_function} runs of {name}")
            found[name] = PolicySeeds(
                policy=name,
                rise_steps=tuple(table["rise_steps_per_seed"]),
                highest_reward=tuple(float(v) for v in table["highest_reward_per_seed"]),
                rise_iqm=tuple(table["rise_steps_iqm"]),
                highest_iqm=tuple(table["highest_reward_iqm"]),
                # the study table's budget: the last evaluation's env steps
                budget=int(np.max(result["runs"][cost_function]["eval_steps"])),
                device=result.get("meta", {}).get("device", "?"),
                source=str(path),
            )
    return {p: found[p] for p in POLICIES if p in found}


def rise_claims(seeds: dict) -> list[dict]:
    """Each rise-step claim whose two policies are present: the ratio of the seeds' rise-step
    IQMs with its interval, and whether the interval holds the paper's ratio."""
    rows = []
    for fast, slow, claimed, words in RISE_CLAIMS:
        if fast not in seeds or slow not in seeds:
            continue
        a, b = seeds[fast], seeds[slow]
        point, low, high = seed_statistics.ratio_interval(
            a.rise_for_statistics, b.rise_for_statistics
        )
        if low <= claimed <= high:
            verdict = "holds"
        else:
            verdict = "fewer steps than claimed" if high < claimed else "more steps than claimed"
        bound = _censoring(a.never_reached > 0, b.never_reached > 0)
        rows.append(
            dict(fast=fast, slow=slow, claimed=claimed, words=words, ratio=point, low=low)
            | dict(high=high, verdict=verdict, bound=bound)
        )
    return rows


def _censoring(fast_censored: bool, slow_censored: bool) -> str:
    """What seeds counted at the budget make of a ratio fast / slow."""
    if fast_censored and slow_censored:
        return "both censored"
    if slow_censored:
        return "upper bound"
    return "lower bound" if fast_censored else ""


def reward_order(seeds: dict) -> list[dict]:
    """Each neighbouring pair of the paper's reward order that is present: the ratio of their
    highest-reward IQMs with its interval, and whether it lies above 1 (the order holds), below 1
    (reversed) or holds 1 (not separated)."""
    present = [p for p in REWARD_ORDER if p in seeds]
    rows = []
    for upper, lower in zip(present, present[1:], strict=False):
        point, low, high = seed_statistics.ratio_interval(
            seeds[upper].highest_reward, seeds[lower].highest_reward
        )
        verdict = "holds" if low > 1 else "reversed" if high < 1 else "not separated"
        rows.append(
            dict(upper=upper, lower=lower, ratio=point, low=low, high=high, verdict=verdict)
        )
    return rows


def policy_rows(seeds: dict) -> list[dict]:
    """Per policy: seeds, budget, rise-step median and IQM with interval, share never reaching
    700, highest-reward IQM with interval."""
    rows = []
    for name, s in seeds.items():
        rows.append(
            dict(
                policy=name,
                seeds=len(s.rise_steps),
                budget=s.budget,
                device=s.device,
                rise_median=float(np.median(s.rise_for_statistics)),
                rise_iqm=s.rise_iqm,
                never_reached=s.never_reached,
                highest_iqm=s.highest_iqm,
            )
        )
    return rows


def rise_profile(s: PolicySeeds, steps: np.ndarray) -> np.ndarray:
    """(3, len(steps)): the share of seeds that have reached 700 by each step, and its interval."""
    reached = np.array([np.inf if r is None else r for r in s.rise_steps])
    return np.array([seed_statistics.share_interval(reached <= t) for t in steps]).T


def reward_profile(s: PolicySeeds, thresholds: np.ndarray) -> np.ndarray:
    """(3, len(thresholds)): the share of seeds whose highest reward exceeds each threshold
    (rliable's performance profile), and its interval."""
    return seed_statistics.performance_profile_band(s.highest_reward, thresholds)


def _steps(n: int) -> str:
    """Env steps as 3e5 or 3.05e5."""
    mantissa, exponent = f"{n:.2e}".split("e")
    return f"{float(mantissa):g}e{int(exponent)}"


def _cell(point: float, low: float, high: float, spec: str) -> str:
    return f"{point:{spec}} [{low:{spec}}–{high:{spec}}]"


def _table(header: Sequence[str], rows: list[str]) -> list[str]:
    """A markdown table's lines (none where there are no rows)."""
    if not rows:
        return []
    return ["| " + " | ".join(header) + " |", "|" + "---|" * len(header), *rows]


def _policy_lines(seeds: dict) -> list[str]:
    rows = []
    for r in policy_rows(seeds):
        cells = (
            r["policy"],
            str(r["seeds"]),
            _steps(r["budget"]),
            f"{1e-5 * r['rise_median']:.2f}",
            _cell(*(1e-5 * v for v in r["rise_iqm"]), ".2f"),
            f"{r['never_reached']}/{r['seeds']}",
            _cell(*r["highest_iqm"], ".0f"),
            f"{PAPER['rise_steps'][r['policy']]}, {PAPER['highest_reward'][r['policy']]}",
        )
        rows.append("| " + " | ".join(cells) + " |")
    header = ("policy", "seeds", "env steps", "rise steps (×1e5): median", "IQM [95 % CI]")
    header += ("never reached 700", "highest reward IQM [95 % CI]")
    header += ("paper: rise steps, highest reward",)
    return _table(header, rows)


def _claim_lines(seeds: dict) -> list[str]:
    rows = []
    for c in rise_claims(seeds):
        note = f" ({c['bound']}: seeds that never rose counted at the budget)" if c["bound"] else ""
        ratio = _cell(c["ratio"], c["low"], c["high"], ".3f") + note
        claimed = f"{c['words']} ({c['claimed']:.2f})"
        rows.append(f"| {c['fast']} / {c['slow']} | {claimed} | {ratio} | {c['verdict']} |")
    header = ("rise-step claim", "paper", "ours: ratio of IQMs [95 % CI]", "verdict")
    return _table(header, rows)


def _order_lines(seeds: dict) -> list[str]:
    rows = [
        f"| {o['upper']} > {o['lower']} | {_cell(o['ratio'], o['low'], o['high'], '.3f')} "
        f"| {o['verdict']} |"
        for o in reward_order(seeds)
    ]
    header = ("highest-reward order (paper)", "ours: ratio of IQMs [95 % CI]", "verdict")
    return _table(header, rows)


def markdown(seeds: dict) -> str:
    """The per-policy table and the claims' tables, a blank line between them."""
    tables = [_policy_lines(seeds), _claim_lines(seeds), _order_lines(seeds)]
    return "\n\n".join("\n".join(t) for t in tables if t) + "\n"


def summary(seeds: dict) -> dict:
    """Everything the tables show, as JSON-ready values, with each policy's seeds."""
    return dict(
        policies={n: dataclasses.asdict(s) for n, s in seeds.items()},
        per_policy=policy_rows(seeds),
        rise_claims=rise_claims(seeds),
        reward_order=reward_order(seeds),
    )


def figure(seeds: dict, path: str | Path) -> Path:
    """Distributions over seeds (top) and performance profiles with 95 % bands (bottom) of rise
    steps (left) and highest reward (right)."""
    fig, axes = plt.subplots(2, 2, figsize=(11, 8))
    budget = max(s.budget for s in seeds.values())
    steps = np.linspace(0, budget, PROFILE_POINTS)
    rewards = [r for s in seeds.values() for r in s.highest_reward]
    thresholds = np.linspace(min(rewards), max(rewards), PROFILE_POINTS)
    rng = np.random.default_rng(0)
    for i, (name, s) in enumerate(seeds.items()):
        rise = 1e-5 * s.rise_for_statistics
        jitter = i + rng.uniform(-0.25, 0.25, rise.size)
        never = np.array([r is None for r in s.rise_steps])
        axes[0, 0].scatter(jitter[~never], rise[~never], s=6, alpha=0.5)
        axes[0, 0].scatter(jitter[never], rise[never], s=12, marker="x", color="k")
        axes[0, 1].scatter(jitter, s.highest_reward, s=6, alpha=0.5)
        axes[0, 0].boxplot([rise], positions=[i], widths=0.6, showfliers=False)
        axes[0, 1].boxplot([s.highest_reward], positions=[i], widths=0.6, showfliers=False)
        for ax, band, x in (
            (axes[1, 0], rise_profile(s, steps), 1e-5 * steps),
            (axes[1, 1], reward_profile(s, thresholds), thresholds),
        ):
            ax.plot(x, band[0], label=f"{name} ({rise.size} seeds)")
            ax.fill_between(x, band[1], band[2], alpha=0.25)
    for ax in axes[0]:
        ax.set_xticks(range(len(seeds)), list(seeds))
    axes[0, 0].set(ylabel="rise steps (×1e5; × never reached, at the budget)")
    axes[0, 1].set(ylabel="highest evaluation return")
    axes[1, 0].set(xlabel="env steps (×1e5)", ylabel="share of seeds that reached 700")
    axes[1, 1].set(xlabel="highest return τ", ylabel="share of seeds above τ")
    for ax in axes[1]:
        ax.set_ylim(0, 1.02)
        ax.legend(fontsize=8)
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def write(seeds: dict, out: str | Path) -> tuple[str, Path]:
    """seeds.md, seeds.json and seeds.png in `out`; returns the markdown and the folder."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    text = markdown(seeds)
    (out / "seeds.md").write_text(text)
    write_json(summary(seeds), out / "seeds.json")
    figure(seeds, out / "seeds.png")
    return text, out


def parse_args(argv: Sequence[str] | None = None) -> argparse.Namespace:
    """`benchmarks/many_seeds.py`'s flags: study folders, --out and --cost-function."""
    p = argparse.ArgumentParser(
        description="Each policy's rise steps and highest reward over many seeds, from several "
        "study folders, with the paper's claims tested against 95 % bootstrap intervals."
    )
    p.add_argument("folders", nargs="+", help="folders written by benchmarks/rise_steps.py")
    p.add_argument("--out", required=True, help="folder for seeds.md, seeds.json, seeds.png")
    p.add_argument("--cost-function", default="early_stop", choices=COST_FUNCTIONS)
    return p.parse_args(argv)


def main(argv: Sequence[str] | None = None) -> None:
    """`benchmarks/many_seeds.py`: read the folders, write seeds.md, seeds.json and seeds.png
    to --out, print the table."""
    args = parse_args(argv)
    try:
        check_path_kind("--out", args.out)
        for folder in args.folders:
            check_path_kind("", folder, "study folder")
        policies = load(args.folders, args.cost_function)
    except ValueError as problem:
        exit_bad_input(problem)
    text, out = write(policies, args.out)
    print(f"full results in {out}/seeds.json, figure {out}/seeds.png\n")
    print(text, end="")
