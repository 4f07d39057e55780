"""Table II from a study's results: rise steps and times, highest reward, the evaluation's
metrics and falls, ours beside the paper's, and the per-seed and per-group details."""

import json
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from mjx_quad.analysis import seed_statistics
from mjx_quad.analysis.study.protocol import POLICIES
from mjx_quad.learn.agents.td3 import TD3Config
from mjx_quad.run import curves
from mjx_quad.sim.robot import PhysicsConfig

PAPER = {  # the paper's Table II, averaged over five seeds
    "rise_steps": {"direct": 2.6, "structured": 1.8, "highly_structured": 0.6},  # x1e5
    "rise_time_min": {"direct": 65, "structured": 45, "highly_structured": 3},
    "highest_reward": {"direct": 821.17, "structured": 867.53, "highly_structured": 832.08},
    "std_pitch": {"direct": 0.86, "structured": 0.17, "highly_structured": 0.09},
    "std_height": {"direct": 0.14, "structured": 0.08, "highly_structured": 0.04},
    "cot": {"direct": 4.97, "structured": 3.98, "highly_structured": 2.63},
}


def _final_median_per_output(result: dict, name: str) -> dict[str, float] | None:
    """{output name: median over seeds of its saturation at the last evaluation} of one cost
    function; None for results without per-output records."""
    per_output = result["runs"][name].get("eval_saturation_per_output")
    if per_output is None or "action_names" not in result:
        return None
    final = np.median(np.array(per_output, float)[:, -1], axis=0)
    return dict(zip(result["action_names"], final.tolist(), strict=True))


def curve_table(result: dict, name: str) -> dict:
    """Rise step (seed mean and per seed), rise time and highest reward of one cost function."""
    returns = np.array(result["runs"][name]["eval_returns"], float)
    # env steps actually done at each evaluation (one-step DDPG finishes whole episodes, so its
    # evaluations can come up to a round of episodes after the nominal grid point)
    run_steps = np.array(result["runs"][name]["eval_steps"], float)
    steps = run_steps.mean(axis=0)
    mean = np.nan_to_num(np.nanmean(returns, axis=0), nan=-np.inf)
    hits = np.nonzero(mean >= curves.RISE_LEVEL)[0]
    rise = int(round(steps[hits[0]])) if hits.size else None
    # the wall time at which the point was known
    rise_time = result["chunk_end_s"][int(hits[0])] if hits.size else None
    per_seed = [curves.rise_step(s, r) for s, r in zip(run_steps, returns, strict=True)]
    saturation = result["runs"][name].get("eval_saturation")  # not in older results
    best = np.nanmax(returns, axis=1)
    budget = int(run_steps.max())  # a seed that never rose counts here (a lower bound)
    return {
        "rise_steps": rise,
        "rise_steps_per_seed": per_seed,
        "rise_time_s": rise_time,
        "highest_reward": curves.highest_reward(returns),
        "highest_reward_per_seed": best.tolist(),
        # interquartile mean over seeds and its 95 % bootstrap interval: (IQM, low, high)
        "highest_reward_iqm": seed_statistics.interval(best),
        "rise_steps_iqm": seed_statistics.interval(
            seed_statistics.rise_steps_for_statistics(per_seed, budget)
        ),
        "never_reached_share": seed_statistics.share_not_reached(per_seed),
        "final_return_per_seed": returns[:, -1].tolist(),
        "final_saturation_per_seed": None if saturation is None else [s[-1] for s in saturation],
        "saturated_seeds": None if saturation is None else curves.saturated_seeds(saturation),
        "final_saturation_per_output_median": _final_median_per_output(result, name),
        "steps": steps.tolist(),
    }


def _fmt(x, spec: str) -> str:
    return "—" if x is None else format(x, spec)


def _get(result: dict, name: str, key: str, scale: float = 1.0):
    value = result["table"].get(name, {}).get(key)
    return None if value is None else value * scale


def _mean_std(value: dict) -> str:
    """A summary's {'mean', 'std'} over seeds as "mean ± std"."""
    return f"{_fmt(value['mean'], '.3g')} ± {_fmt(value['std'], '.2g')}"


def _metric(result: dict, variant: str, key: str) -> str:
    if not result.get("evaluation"):
        return "—"
    return _mean_std(result["evaluation"][variant][key])


def _falls(result: dict, variant: str) -> str:
    if not result.get("evaluation"):
        return "—"
    e = result["evaluation"][variant]
    return f"{e['falls']}/{e['seeds']}"


def _seed_spread(result: dict, name: str) -> str:
    """Mean ± std over seeds of each seed's highest evaluation return."""
    table = result["table"].get(name)
    if not table:
        return "—"
    best = np.array(table["highest_reward_per_seed"], float)
    return f"{np.nanmean(best):.0f} ± {np.nanstd(best):.0f}"


def _iqm(result: dict, name: str, key: str, scale: float) -> str:
    """An interquartile mean over seeds with its 95 % bootstrap interval (older results: —)."""
    value = result["table"].get(name, {}).get(key)
    if value is None:
        return "—"
    point, low, high = (scale * v for v in value)
    spec = ".2f" if scale != 1.0 else ".0f"
    return f"{point:{spec}} [{low:{spec}}–{high:{spec}}]"


def _seed_rises(result: dict, name: str) -> str:
    """Median [min–max] of the seeds' own rise steps, and how many seeds rose."""
    table = result["table"].get(name)
    if not table:
        return "—"
    rises = [x for x in table["rise_steps_per_seed"] if x is not None]
    seeds = len(table["rise_steps_per_seed"])
    if not rises:
        return f"none of {seeds}"
    low, mid, high = (1e-5 * v for v in (min(rises), float(np.median(rises)), max(rises)))
    return f"{mid:.2f} [{low:.2f}–{high:.2f}], {len(rises)}/{seeds}"


def _compile_cell(result: dict) -> str:
    """Compile seconds, and how many of them training waited for where a compile was hidden."""
    waited = result.get("compile_wait_s", result["compile_s"])
    if waited > result["compile_s"] - 0.05:
        return f"{result['compile_s']:.1f}"
    return f"{result['compile_s']:.1f} ({waited:.1f} waited)"


def physics_differences(physics: dict) -> str:
    """The solver settings of a run's stored physics config that differ from the defaults, as
    a phrase to append to "physics 0.005 s x 2" (empty where all are the defaults)."""
    default = PhysicsConfig()
    phrases = {
        "solver_iterations": lambda v: f"{v} solver iterations",
        "ls_iterations": lambda v: f"{v} line-search iterations",
        "implicit_damping": lambda v: "implicit damping" if v else "explicit damping",
        "xml_path": lambda v: f"robot XML {v}",
    }
    changed = [
        phrase(physics[k])
        for k, phrase in phrases.items()
        if k in physics and physics[k] != getattr(default, k)
    ]
    return "".join(f", {phrase}" for phrase in changed)


def _gait(meta: dict) -> str:
    """The planner's gait where it is not the paper's trot."""
    gait = meta.get("gait", "trot")
    return "" if gait == "trot" else f", gait {gait}"


def _run_line(policy: str, result: dict, meta: dict) -> str:
    """What one policy's runs were: device, seeds, steps, settings that differ from the paper's,
    and whether every chunk ran."""
    r, m = result, meta
    done = len(r["chunk_end_s"])
    planned = m["total_steps"] // r["config"]["eval_every"] if "config" in r else done
    status = "complete" if done >= planned else f"cut off after {done} of {planned} chunks"
    learning = ""  # named only where it differs from the paper's
    if m.get("updates_per_step", 1.0) != 1.0:
        learning += f", {m['updates_per_step']:g} updates per env step"
    if m.get("batch_size", TD3Config.batch_size) != TD3Config.batch_size:
        learning += f", minibatch {m['batch_size']}"
    physics = physics_differences(r.get("config", {}).get("physics", {}))
    return (
        f"- {policy}: {m['device']}, {m['seeds']} seeds x {m['total_steps']} env steps, "
        f"{m['num_envs']} envs per run{learning}, physics {m['physics_dt']} s x "
        f"{m['substeps']}{physics}{_gait(m)}; {status}."
    )


def markdown(results: dict) -> str:
    """Table II, ours beside the paper's, plus the per-seed details."""
    policies = [p for p in POLICIES if p in results["policies"]]
    lines = []
    for p in policies:
        r = results["policies"][p]
        lines.append(_run_line(p, r, r.get("meta", results.get("meta", {}))))
    lines += [
        "",
        "| | " + " | ".join(f"{p} (ours) | {p} (paper)" for p in policies) + " |",
        "|---" * (2 * len(policies) + 1) + "|",
    ]

    def row(label, ours, paper_key=None, spec=".3g"):
        cells = []
        for p in policies:
            paper = PAPER[paper_key].get(p) if paper_key else None  # residual: no paper value
            cells += [ours(results["policies"][p]), _fmt(paper, spec)]
        lines.append(f"| {label} | " + " | ".join(cells) + " |")

    for name in ("early_stop", "no_early_stop"):
        if not any(name in r["table"] for r in results["policies"].values()):
            continue
        tag = "early stop" if name == "early_stop" else "no early stop"
        row(
            f"rise steps (x1e5), {tag}",
            lambda r, n=name: _fmt(_get(r, n, "rise_steps", 1e-5), ".2f"),
            "rise_steps" if name == "early_stop" else None,
        )
        row(
            f"rise time (min), {tag}",
            lambda r, n=name: _fmt(_get(r, n, "rise_time_s", 1 / 60), ".2f"),
            "rise_time_min" if name == "early_stop" else None,
        )
        row(
            f"highest reward, {tag}",
            lambda r, n=name: _fmt(_get(r, n, "highest_reward"), ".1f"),
            "highest_reward" if name == "early_stop" else None,
        )
        row(f"per seed: rise steps (x1e5), {tag}", lambda r, n=name: _seed_rises(r, n))
        row(f"per seed: highest reward, {tag}", lambda r, n=name: _seed_spread(r, n))
        row(
            f"per seed: rise steps IQM [95 % CI] (x1e5), {tag}",
            lambda r, n=name: _iqm(r, n, "rise_steps_iqm", 1e-5),
        )
        row(
            f"per seed: highest reward IQM [95 % CI], {tag}",
            lambda r, n=name: _iqm(r, n, "highest_reward_iqm", 1.0),
        )
    for key, label in (
        ("std_pitch", "std of pitch (rad)"),
        ("std_height", "std of height (m)"),
        ("cot", "COT"),
        ("cot_positive_work", "COT, positive work only"),
        ("periodicity", "gait periodicity score (0 = periodic)"),
    ):
        row(label, lambda r, k=key: _metric(r, "torso", k), key if key in PAPER else None)
    row("falls in the disturbance test (torso push)", lambda r: _falls(r, "torso"))
    row("falls, push on every body (authors' code)", lambda r: _falls(r, "all_bodies"))
    row("compile (s)", _compile_cell)
    row("training wall time (s)", lambda r: f"{r['chunk_end_s'][-1]:.1f}")
    lines += ["", "Per seed (early stop): rise steps; highest reward"]
    for p in policies:
        t = results["policies"][p]["table"].get("early_stop")
        if t:
            rises = ", ".join("—" if s is None else f"{s}" for s in t["rise_steps_per_seed"])
            best = ", ".join(f"{x:.0f}" for x in t["highest_reward_per_seed"])
            lines.append(f"- {p}: [{rises}]; [{best}]")
    lines += ["", *group_lines(results, policies), *variant_evaluation_lines(results, policies)]
    return "\n".join(lines)


def group_lines(results: dict, policies: list[str]) -> list[str]:
    """Every group of runs: the seed-mean curve's rise step and highest reward, the seeds' IQMs
    with their 95 % intervals, how many seeds reached 700, how many ended with a saturated actor
    (`curves.SATURATED_SHARE` of its outputs at |pre-activation| > 3)."""
    lines = [
        "| policy | runs | observations | rise steps (x1e5) | highest reward | "
        "per seed: rise-step IQM (x1e5) | per seed: highest-reward IQM | seeds reaching 700 | "
        "saturated at the end | final saturation (median) |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for p in policies:
        r = results["policies"][p]
        for name, run in r["runs"].items():
            t = r["table"][name]
            seeds = len(t["rise_steps_per_seed"])
            rose = sum(x is not None for x in t["rise_steps_per_seed"])
            final = t.get("final_saturation_per_seed")
            median = "—" if not final else f"{np.nanmedian(np.array(final, float)):.2f}"
            saturated = "—" if final is None else f"{t['saturated_seeds']}/{seeds}"
            observations = {True: "normalized", False: "raw"}.get(
                run.get("normalize_observations"),
                "—",  # a cut-off run's partial curves: unknown
            )
            if p == "highly_structured":
                observations = "v_d only"
            rise = _fmt(_get(r, name, "rise_steps", 1e-5), ".2f")
            rise_iqm = _iqm(r, name, "rise_steps_iqm", 1e-5)
            reward_iqm = _iqm(r, name, "highest_reward_iqm", 1.0)
            lines.append(
                f"| {p} | {name} | {observations} | {rise} | {t['highest_reward']:.1f} "
                f"| {rise_iqm} | {reward_iqm} | {rose}/{seeds} | {saturated} | {median} |"
            )
    return lines


def variant_evaluation_lines(results: dict, policies: list[str]) -> list[str]:
    """The disturbance test of every variant group, the early-stop defaults' beside it (none
    where no result has variant evaluations)."""
    rows = []
    for p in policies:
        r = results["policies"][p]
        tests = r.get("variant_evaluations") or {}
        if not tests:
            continue
        summaries = {r["evaluation"]["trained_with"]: r["evaluation"]["torso"]}
        summaries |= {name: test["torso"] for name, test in tests.items()}
        for name, summary in summaries.items():
            keys = ("std_pitch", "cot", "cot_positive_work")
            cells = " | ".join(_mean_std(summary[k]) for k in keys)
            rows.append(f"| {p} | {name} | {cells} | {summary['falls']}/{summary['seeds']} |")
    if not rows:
        return []
    return [
        "",
        "| policy | runs | std of pitch (rad) | COT | COT, positive work | falls (torso push) |",
        "|---|---|---|---|---|---|",
        *rows,
    ]


def load_results(paths: Sequence[str]) -> dict:
    """Merge results.json files (later files win per policy), their tables recomputed from the
    curves. A partial_<policy>.json beside a results.json (a policy cut off by a time limit)
    joins it as curves without evaluation."""
    merged = {"meta": {}, "policies": {}}
    for path in map(Path, paths):
        results = json.loads(path.read_text())
        meta = {k: v for k, v in results["meta"].items() if k != "wall_s"}
        merged["meta"] = merged["meta"] or meta
        for name, result in results["policies"].items():
            result = {"meta": result.get("meta", meta), **result}
            # the table anew from the stored curves, so a replot shows today's rows
            result["table"] = {run: curve_table(result, run) for run in result["runs"]}
            merged["policies"][name] = result
        for partial in sorted(path.parent.glob("partial_*.json")):
            name = partial.stem.removeprefix("partial_")
            if name not in results["policies"]:
                data = json.loads(partial.read_text())
                # the same invocation trained the finished policies with the same eval_every
                sibling = next(iter(results["policies"].values()), {}).get("config", {})
                eval_every = data.get("eval_every", sibling.get("eval_every"))
                merged["policies"][name] = _from_partial(data, meta, eval_every)
    return merged


def _from_partial(partial: dict, meta: dict, eval_every: int) -> dict:
    names, seeds = partial["cost_functions"], meta["seeds"]
    runs = {}
    for k, name in enumerate(names):
        part = slice(k * seeds, (k + 1) * seeds)
        runs[name] = {
            "eval_steps": partial["eval_steps"][part],
            "eval_returns": partial["eval_returns"][part],
        }
    meta = dict(meta, num_envs=partial.get("num_envs", meta.get("num_envs")))
    result = {"meta": meta, "runs": runs, "evaluation": None, **partial}
    result["config"] = {"eval_every": eval_every}
    result["table"] = {name: curve_table(result, name) for name in names}
    return result
