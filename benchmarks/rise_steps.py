"""The paper's Table II and Figures 3-5 by one command: train, evaluate, tabulate, plot.

For each policy, both cost functions (early stop off and on) x `--seeds` seeds train in ONE
jitted program (`early_stop` is a traced value, so the 2N runs are one vmapped batch). The host
drives it chunk by chunk (one chunk = `--eval-every` env steps per run and its evaluation) only
to time it: compile is timed apart, and the rise time is the wall time from the first chunk to
the chunk at which the seed-mean curve reaches 700. Afterwards the best actor of each early-stop
seed runs the disturbance test and the constant-speed gait run (`mjx_quad.evaluate`), with the
push on the torso (the paper) and on every body (the authors' code).

Writes to `--out`: table2.md (ours beside the paper's), results.json (everything, curves and
rollouts included), best_actors.npz, fig3_learning_curves.png, fig4_disturbance.png,
fig5_orbits.png.

    python benchmarks/rise_steps.py                 # GPU: 3 policies x 5 seeds x 3e5 steps
    python benchmarks/rise_steps.py --policies highly_structured --seeds 2 --total-steps 2e4

On a CPU the defaults shrink to 2 seeds x 15 000 steps (the first 10 000 are random actions,
so this only shows the pipeline run end to end; pass the flags above for real numbers).
`--replot results.json` redraws the table and figures from an earlier run without training.
`--overlap-compile` compiles the next policy's program on a worker thread while the current one
trains and is evaluated, so only the first compile is waited for (the rise times of all but the
last policy are then measured while the host also compiles).
"""

import argparse
import dataclasses
import functools
import json
import sys
import time
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

REPO_ROOT = Path(__file__).resolve().parent.parent
if str(REPO_ROOT) not in sys.path:
    sys.path.insert(0, str(REPO_ROOT))

from benchmarks.physics_flags import add_physics_arguments, physics_config  # noqa: E402
from benchmarks.throughput import environment_info  # noqa: E402
from mjx_quad import curves, evaluate, plots  # noqa: E402
from mjx_quad.cli_config import exit_bad_input, updates_problem  # noqa: E402
from mjx_quad.compilation_cache import follow_environment  # noqa: E402
from mjx_quad.config import NETWORK_PRECISIONS, AgentConfig, TrainConfig  # noqa: E402
from mjx_quad.env import TaskConfig  # noqa: E402
from mjx_quad.robot import PhysicsConfig  # noqa: E402
from mjx_quad.sharding import compile_chunk, sharded_programs  # noqa: E402
from mjx_quad.trainer import Training, make_train, policy_function, seed_keys  # noqa: E402

POLICIES = ("direct", "structured", "highly_structured")
COST_FUNCTIONS = {"no_early_stop": False, "early_stop": True}
PAPER = {  # the paper's Table II, averaged over five seeds
    "rise_steps": {"direct": 2.6, "structured": 1.8, "highly_structured": 0.6},  # x1e5
    "rise_time_min": {"direct": 65, "structured": 45, "highly_structured": 3},
    "highest_reward": {"direct": 821.17, "structured": 867.53, "highly_structured": 832.08},
    "std_pitch": {"direct": 0.86, "structured": 0.17, "highly_structured": 0.09},
    "std_height": {"direct": 0.14, "structured": 0.08, "highly_structured": 0.04},
    "cot": {"direct": 4.97, "structured": 3.98, "highly_structured": 2.63},
}
GPU_DEFAULTS = {"seeds": 5, "total_steps": 300_000}
CPU_DEFAULTS = {"seeds": 2, "total_steps": 15_000}


def parser(add_help: bool = True) -> argparse.ArgumentParser:
    """The flags (`benchmarks/compile_time.py` builds on them)."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0], add_help=add_help)
    p.add_argument("--policies", default=",".join(POLICIES), help="comma list")
    p.add_argument("--seeds", type=int, default=None, help="seeds per policy and cost function")
    p.add_argument("--total-steps", type=float, default=None, help="env steps per run")
    p.add_argument("--num-envs", type=int, default=10, help="parallel envs per run (paper: 1)")
    p.add_argument("--updates-per-step", type=float, default=1.0, help="update-to-data ratio")
    p.add_argument(
        "--batch-size", type=int, default=AgentConfig.batch_size, help="minibatch per update"
    )
    p.add_argument("--eval-every", type=int, default=5000, help="env steps between evaluations")
    p.add_argument("--cost-functions", default="both", choices=("both", *COST_FUNCTIONS))
    p.add_argument(
        "--normalize-observations",
        action="store_true",
        help="TD3 policies: running mean/std of the inputs (agent.normalize_observations=true)",
    )
    p.add_argument(
        "--compare-normalization",
        action="store_true",
        help="TD3 policies: also --seeds early-stop runs with the other normalization setting",
    )
    p.add_argument(
        "--matmul-precision",
        default=AgentConfig.matmul_precision,
        choices=tuple(NETWORK_PRECISIONS),
        help="the networks' matmul precision (the physics runs at highest)",
    )
    add_physics_arguments(p)
    p.add_argument("--episode-steps", type=int, default=TaskConfig().episode_steps)
    p.add_argument("--seed", type=int, default=0, help="base PRNG seed")
    p.add_argument("--out", default="results/rise_steps", help="output folder")
    p.add_argument("--replot", default="", help="results.json of an earlier run: redraw only")
    p.add_argument(
        "--overlap-evaluation",
        action="store_true",
        help="step each evaluation beside later chunks' training envs (overlap_evaluation=true)",
    )
    p.add_argument(
        "--overlap-compile",
        action="store_true",
        help="compile the next policy's program while the current one trains",
    )
    return p


def resolve_defaults(args: argparse.Namespace) -> argparse.Namespace:
    """Seeds and steps not given default by backend (see the module docstring)."""
    defaults = GPU_DEFAULTS if jax.default_backend() != "cpu" else CPU_DEFAULTS
    args.cpu_defaults = defaults is CPU_DEFAULTS and None in (args.seeds, args.total_steps)
    if args.seeds is None:
        args.seeds = defaults["seeds"]
    args.total_steps = int(
        defaults["total_steps"] if args.total_steps is None else args.total_steps
    )
    return args


def parse_args(argv: Sequence[str] | None = None) -> argparse.Namespace:
    """The flags, with seeds and steps defaulted by backend where not given."""
    return resolve_defaults(parser().parse_args(argv))


def check_args(args: argparse.Namespace) -> None:
    """One clear sentence and exit code 2 for a bad flag."""
    unknown = [p for p in args.policies.split(",") if p not in POLICIES]
    problems = []
    if unknown:
        problems.append(f"unknown policy {unknown[0]!r}: choose from {', '.join(POLICIES)}")
    if args.seeds < 1:
        problems.append("--seeds must be at least 1")
    if args.num_envs < 1 or args.eval_every % args.num_envs:
        problems.append("--num-envs must be positive and divide --eval-every")
    flags = ("--updates-per-step", "--num-envs")
    if (problem := updates_problem(args.updates_per_step, args.num_envs, flags)) is not None:
        problems.append(problem)
    if args.batch_size < 1:
        problems.append("--batch-size must be at least 1")
    if args.total_steps < args.eval_every:
        problems.append("--total-steps must be at least --eval-every")
    if problems:
        exit_bad_input(problems[0])


def train_config(args: argparse.Namespace, policy: str) -> TrainConfig:
    """The training run of one policy (the early_stop field is overridden per run)."""
    return TrainConfig(
        policy=policy,
        seeds=args.seeds,
        seed=args.seed,
        total_steps=args.total_steps,
        num_envs=args.num_envs,
        updates_per_step=args.updates_per_step,
        agent=AgentConfig(
            batch_size=args.batch_size,
            normalize_observations=args.normalize_observations and policy != "highly_structured",
            matmul_precision=args.matmul_precision,
        ),
        eval_every=args.eval_every,
        overlap_evaluation=args.overlap_evaluation,
        task=TaskConfig(episode_steps=args.episode_steps),
        physics=physics_config(args),
        progress=False,
    )


def cost_functions(args: argparse.Namespace) -> dict[str, bool]:
    """The cost functions this invocation trains."""
    if args.cost_functions == "both":
        return COST_FUNCTIONS
    return {args.cost_functions: COST_FUNCTIONS[args.cost_functions]}


def run_groups(args: argparse.Namespace, policy: str) -> dict[str, tuple[bool, bool]]:
    """name -> (early_stop, normalize_observations) of each group of `--seeds` runs in one
    policy's program: the cost functions, then with `--compare-normalization` (TD3 policies)
    early-stop runs with the other normalization setting."""
    normalize = train_config(args, policy).agent.normalize_observations
    groups = {name: (flag, normalize) for name, flag in cost_functions(args).items()}
    if args.compare_normalization and policy != "highly_structured":
        groups[f"early_stop_{'raw' if normalize else 'normalized'}"] = (True, not normalize)
    return groups


def policy_program(
    args: argparse.Namespace, policy: str
) -> tuple[Training, jax.Array, tuple[jax.Array, jax.Array]]:
    """One policy's program: its `Training`, and the PRNG keys and (early_stop,
    normalize_observations) flags of its runs (`run_groups` in order, `--seeds` runs each)."""
    cfg = train_config(args, policy)
    groups = list(run_groups(args, policy).values())
    flags = tuple(jnp.repeat(jnp.array(column), args.seeds) for column in zip(*groups, strict=True))
    keys = jnp.tile(seed_keys(cfg), (len(groups), 1))  # the same seeds in every group
    return make_train(cfg), keys, flags


@dataclasses.dataclass
class CompiledPolicy:
    """One policy's program, ready to train: the initial state of its runs and its chunk."""

    training: Training  # its config names the policy
    state: Any  # the runs' TrainState, placed on the devices
    chunk: Callable  # the compiled chunk (donates its argument)
    compile_s: float  # initial state + trace + lower + XLA compile, as timed where it ran


def compile_policy(args: argparse.Namespace, policy: str) -> CompiledPolicy:
    """Build one policy's program, its runs' initial state and its compiled chunk."""
    training, keys, flags = policy_program(args, policy)
    start = time.perf_counter()
    init, chunk, _ = sharded_programs(training, keys)
    state = init(keys, *flags)
    chunk = compile_chunk(chunk, state)
    return CompiledPolicy(training, state, chunk, time.perf_counter() - start)


def compiled_in_turn(
    policies: Sequence[str], compile_one: Callable[[str], Any], overlap: bool
) -> Iterator[tuple[Any, float]]:
    """Each policy's `compile_one(policy)`, in order, with the seconds the caller waited for it.

    Without `overlap` a policy compiles when the caller asks for it, after the previous one is
    done. With it, the next policy compiles on a worker thread as soon as the current one is
    handed out: XLA's compile runs outside Python's lock, so it overlaps the caller's training.
    """
    with ThreadPoolExecutor(max_workers=1) as pool:
        pending = pool.submit(compile_one, policies[0]) if overlap else None
        for i, policy in enumerate(policies):
            start = time.perf_counter()
            compiled = pending.result() if overlap else compile_one(policy)
            waited = time.perf_counter() - start
            if overlap and i + 1 < len(policies):
                pending = pool.submit(compile_one, policies[i + 1])
            yield compiled, waited


def train_policy(
    args: argparse.Namespace, compiled: CompiledPolicy, compile_wait_s: float
) -> tuple[dict, dict]:
    """Both cost functions x seeds of one policy in one program.

    Returns the curves and timings (JSON-ready) and, apart, the best actors per cost function.
    """
    training, state, chunk = compiled.training, compiled.state, compiled.chunk
    cfg = training.config
    policy = cfg.policy
    groups = run_groups(args, policy)
    names = list(groups)
    compile_s = compiled.compile_s

    chunk_end_s = []
    run_start = time.perf_counter()
    partial = Path(args.out) / f"partial_{policy}.json"
    lag = training.evaluation_lag
    for i in range(training.num_chunks):
        state = jax.block_until_ready(chunk(state, np.int32(i)))
        chunk_end_s.append(time.perf_counter() - run_start)
        point = training.evaluation_in_chunk(i)
        recorded = 0 if point is None else point + 1
        eval_steps, eval_returns = jax.device_get(
            (state.progress.eval_steps[:, :recorded], state.progress.eval_returns[:, :recorded])
        )
        if point is None:
            means = "first point in the next chunk"
        else:
            returns = eval_returns[:, point].reshape(len(names), args.seeds)
            means = ", ".join(f"{n} {r.mean():7.1f}" for n, r in zip(names, returns, strict=True))
        print(
            f"{policy:>17} chunk {i + 1:3d}/{training.num_chunks} "
            f"{chunk_end_s[-1]:7.1f} s  eval: {means}",
            flush=True,
        )
        # what a cut-off run leaves behind: the curves so far
        partial.write_text(
            json.dumps(
                {
                    "cost_functions": names,
                    "seeds": args.seeds,
                    "eval_every": args.eval_every,
                    "evaluation_lag": lag,
                    "compile_s": compile_s,
                    "chunk_end_s": chunk_end_s,
                    "eval_steps": eval_steps.tolist(),
                    "eval_returns": eval_returns.tolist(),
                }
            )
        )
    partial.unlink()
    progress = jax.device_get(state.progress)
    out = {
        "policy": policy,
        "config": dataclasses.asdict(cfg),
        "compile_s": compile_s,
        "compile_wait_s": compile_wait_s,
        "chunk_end_s": chunk_end_s,
        "evaluation_lag": lag,  # chunk i recorded curve point i - lag
        "nonfinite_events": progress.nonfinite_events.tolist(),
        "runs": {},
    }
    actors = {}
    for k, name in enumerate(names):
        part = slice(k * args.seeds, (k + 1) * args.seeds)
        out["runs"][name] = {
            "eval_steps": progress.eval_steps[part].tolist(),
            "eval_returns": progress.eval_returns[part].tolist(),
            "eval_saturation": progress.eval_saturation[part].tolist(),
            "best_return": progress.best_return[part].tolist(),
            "early_stop": groups[name][0],
            "normalize_observations": groups[name][1],
        }
        actors[name] = jax.tree.map(lambda x, part=part: x[part], progress.best_actor)
    return out, actors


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
    # the wall time at which the point was known (results before the overlap have no lag)
    lag = result.get("evaluation_lag", 0)
    rise_time = result["chunk_end_s"][int(hits[0]) + lag] if hits.size else None
    per_seed = [curves.rise_step(s, r) for s, r in zip(run_steps, returns, strict=True)]
    saturation = result["runs"][name].get("eval_saturation")  # not in older results
    return {
        "rise_steps": rise,
        "rise_steps_per_seed": per_seed,
        "rise_time_s": rise_time,
        "highest_reward": curves.highest_reward(returns),
        "highest_reward_per_seed": np.nanmax(returns, axis=1).tolist(),
        "final_return_per_seed": returns[:, -1].tolist(),
        "final_saturation_per_seed": None if saturation is None else [s[-1] for s in saturation],
        "saturated_seeds": None if saturation is None else curves.saturated_seeds(saturation),
        "steps": steps.tolist(),
    }


def evaluate_policy(result: dict, actors: dict, cfg: TrainConfig) -> dict:
    """The disturbance test (torso push and all-body push) and gait run of the early-stop seeds
    (the other cost function's where only that one was trained)."""
    name = "early_stop" if "early_stop" in result["runs"] else "no_early_stop"
    actors = actors[name]
    variants = [evaluate.DisturbanceConfig(), evaluate.DisturbanceConfig(bodies="all")]
    start = time.perf_counter()
    torso, every_body = evaluate.run_test_variants(cfg.env, policy_function(cfg), actors, variants)
    return {
        "trained_with": name,
        "seconds": time.perf_counter() - start,
        "torso": evaluate.summarize(torso, variants[0]),
        "all_bodies": evaluate.summarize(every_body, variants[1]),
        "rollout": {
            "time": torso["disturbance"]["time"][0].tolist(),
            "desired_velocity": torso["disturbance"]["desired_velocity"][0].tolist(),
            "forward_velocity": torso["disturbance"]["forward_velocity"].tolist(),
            "fallen": torso["disturbance"]["fallen"].tolist(),
            "gait_time": torso["gait"]["time"][0].tolist(),
            "gait_joints": torso["gait"]["joints"][0].tolist(),
        },
    }


def _fmt(x, spec: str) -> str:
    return "—" if x is None else format(x, spec)


def _get(result: dict, name: str, key: str, scale: float = 1.0):
    value = result["table"].get(name, {}).get(key)
    return None if value is None else value * scale


def _metric(result: dict, variant: str, key: str) -> str:
    if not result.get("evaluation"):
        return "—"
    value = result["evaluation"][variant][key]
    return f"{_fmt(value['mean'], '.3g')} ± {_fmt(value['std'], '.2g')}"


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


def markdown(results: dict) -> str:
    """Table II, ours beside the paper's, plus the per-seed details."""
    policies = [p for p in POLICIES if p in results["policies"]]
    lines = []
    for p in policies:
        r = results["policies"][p]
        m = r.get("meta", results.get("meta", {}))
        done = len(r["chunk_end_s"])
        lag = r.get("evaluation_lag", 0)
        planned = m["total_steps"] // r["config"]["eval_every"] + lag if "config" in r else done
        status = "complete" if done >= planned else f"cut off after {done} of {planned} chunks"
        learning = ""  # named only where it differs from the paper's
        if m.get("updates_per_step", 1.0) != 1.0:
            learning += f", {m['updates_per_step']:g} updates per env step"
        if m.get("batch_size", AgentConfig.batch_size) != AgentConfig.batch_size:
            learning += f", minibatch {m['batch_size']}"
        physics = physics_differences(r.get("config", {}).get("physics", {}))
        lines.append(
            f"- {p}: {m['device']}, {m['seeds']} seeds x {m['total_steps']} env steps, "
            f"{m['num_envs']} envs per run{learning}, physics {m['physics_dt']} s x "
            f"{m['substeps']}{physics}; {status}."
        )
    lines += [
        "",
        "| | " + " | ".join(f"{p} (ours) | {p} (paper)" for p in policies) + " |",
        "|---" * (2 * len(policies) + 1) + "|",
    ]

    def row(label, ours, paper_key=None, spec=".3g"):
        cells = []
        for p in policies:
            paper = PAPER[paper_key][p] if paper_key else None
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
    lines += ["", *group_lines(results, policies)]
    return "\n".join(lines)


def group_lines(results: dict, policies: list[str]) -> list[str]:
    """Every group of runs: highest reward, how many seeds reached 700, how many ended with a
    saturated actor (`curves.SATURATED_SHARE` of its outputs at |pre-activation| > 3)."""
    lines = [
        "| policy | runs | observations | highest reward | seeds reaching 700 | "
        "saturated at the end | final saturation (median) |",
        "|---|---|---|---|---|---|---|",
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
            observations = "normalized" if run.get("normalize_observations") else "raw"
            if p == "highly_structured":
                observations = "v_d only"
            lines.append(
                f"| {p} | {name} | {observations} | {t['highest_reward']:.1f} | {rose}/{seeds} "
                f"| {saturated} | {median} |"
            )
    return lines


def figures(results: dict, out: Path) -> None:
    """Fig. 3 (learning curves, both cost functions), Fig. 4 (tracking), Fig. 5 (orbits)."""
    policies = [p for p in POLICIES if p in results["policies"]]
    panels = {}
    for name, title in (("no_early_stop", "no early stop"), ("early_stop", "early stop")):
        curves_ = {}
        for p in policies:
            r = results["policies"][p]
            if name in r["runs"]:
                returns = np.array(r["runs"][name]["eval_returns"], float)
                curves_[p] = (np.array(r["table"][name]["steps"]), returns)
        if curves_:
            panels[title] = curves_
    plots.learning_curve_panels(panels, out / "fig3_learning_curves.png")
    config = evaluate.DisturbanceConfig()
    tracking, orbits = {}, {}
    for p in policies:
        if not results["policies"][p].get("evaluation"):
            continue
        roll = results["policies"][p]["evaluation"]["rollout"]
        v = np.array(roll["forward_velocity"])
        seeds = v.shape[0]
        tracking[p] = {
            "time": np.tile(roll["time"], (seeds, 1)),
            "forward_velocity": v,
            "desired_velocity": np.tile(roll["desired_velocity"], (seeds, 1)),
            "fallen": np.array(roll["fallen"]),
        }
        orbits[p] = {
            "time": np.array([roll["gait_time"]]),
            "joints": np.array([roll["gait_joints"]]),
        }
    if tracking:
        plots.disturbance_tracking(tracking, config, out / "fig4_disturbance.png")
        plots.joint_orbits(orbits, config, out / "fig5_orbits.png")


def load_results(paths: Sequence[str]) -> dict:
    """Merge results.json files (later files win per policy). A partial_<policy>.json beside a
    results.json (a policy cut off by a time limit) joins it as curves without evaluation."""
    merged = {"meta": {}, "policies": {}}
    for path in map(Path, paths):
        results = json.loads(path.read_text())
        meta = {k: v for k, v in results["meta"].items() if k != "wall_s"}
        merged["meta"] = merged["meta"] or meta
        for name, result in results["policies"].items():
            merged["policies"][name] = {"meta": result.get("meta", meta), **result}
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
    result = {"meta": meta, "runs": runs, "evaluation": None, **partial}
    result["config"] = {"eval_every": eval_every}
    result["table"] = {name: curve_table(result, name) for name in names}
    return result


def save_actors(actors: dict, path: Path) -> None:
    """Every best actor in one .npz: '<policy>/<cost function>/<param path>' -> (seeds, ...).

    `actors` maps policy -> cost function -> stacked actor parameters.
    """
    arrays = {}
    for p, by_cost in actors.items():
        for name, params in by_cost.items():
            for keypath, leaf in jax.tree_util.tree_leaves_with_path(params):
                arrays[f"{p}/{name}/{jax.tree_util.keystr(keypath)}"] = np.asarray(leaf)
    np.savez_compressed(path, **arrays)


def main(argv: Sequence[str] | None = None) -> None:
    """Train, evaluate, write the table, the JSON and the figures."""
    args = parse_args(argv)
    follow_environment()
    out = Path(args.out)
    if args.replot:
        results = load_results(args.replot.split(","))
        out.mkdir(parents=True, exist_ok=True)
        (out / "table2.md").write_text(markdown(results) + "\n")
        figures(results, out)
        print(markdown(results))
        return
    check_args(args)
    out.mkdir(parents=True, exist_ok=True)
    if args.cpu_defaults:
        print(
            f"CPU: a smaller default ({args.seeds} seeds x {args.total_steps} steps); pass "
            "--seeds and --total-steps for the paper's 5 x 3e5.",
            flush=True,
        )
    results = {
        "meta": {
            "device": jax.devices()[0].device_kind,
            "devices": jax.device_count(),
            "jax": jax.__version__,
            "seeds": args.seeds,
            "total_steps": args.total_steps,
            "num_envs": args.num_envs,
            "updates_per_step": args.updates_per_step,
            "batch_size": args.batch_size,
            "physics_dt": args.physics_dt,
            "substeps": args.substeps,
            "overlap_compile": args.overlap_compile,
            "environment": environment_info(),  # versions, host, XLA_FLAGS
            "command": " ".join(sys.argv),
        },
        "policies": {},
    }
    wall = time.perf_counter()
    actors = {}
    policies = args.policies.split(",")
    compile_one = functools.partial(compile_policy, args)
    for compiled, waited in compiled_in_turn(policies, compile_one, args.overlap_compile):
        policy = compiled.training.config.policy
        result, actors[policy] = train_policy(args, compiled, waited)
        result["table"] = {name: curve_table(result, name) for name in result["runs"]}
        cfg = train_config(args, policy)
        result["evaluation"] = evaluate_policy(result, actors[policy], cfg)
        result["meta"] = dict(results["meta"])
        results["policies"][policy] = result
        results["meta"]["wall_s"] = time.perf_counter() - wall
        save_actors(actors, out / "best_actors.npz")
        (out / "results.json").write_text(json.dumps(results))
    (out / "table2.md").write_text(markdown(results) + "\n")
    figures(results, out)
    print(markdown(results))


if __name__ == "__main__":
    main()
