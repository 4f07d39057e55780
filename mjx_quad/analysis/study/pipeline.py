"""The study end to end: compile each policy's program, train it chunk by chunk (timed), evaluate
the best actors, and write the table, the JSON and the figures."""

import argparse
import dataclasses
import functools
import json
import re
import sys
import time
import zipfile
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from mjx_quad.analysis import evaluate
from mjx_quad.analysis.study.figures import figures
from mjx_quad.analysis.study.protocol import (
    check_args,
    members,
    parse_args,
    policy_program,
    program_groups,
    programs,
    run_groups,
    stacked_settings,
    train_config,
)
from mjx_quad.analysis.study.table import curve_table, load_results, markdown
from mjx_quad.errors import ConfigError, exit_unless_path_kind
from mjx_quad.learn.acting import policy_function
from mjx_quad.learn.agents import td3
from mjx_quad.learn.config import TrainConfig
from mjx_quad.learn.loops.common import default_run_settings
from mjx_quad.learn.make_train import Training
from mjx_quad.run.chunk_loop import run_chunks
from mjx_quad.run.compilation_cache import follow_environment
from mjx_quad.run.garbage_collection import collect_less_often
from mjx_quad.run.measuring import environment_info
from mjx_quad.run.sharding import compile_chunk, sharded_programs
from mjx_quad.sim.env import QuadrupedEnv


@dataclasses.dataclass
class CompiledProgram:
    """One program, ready to train: the initial state of its runs and its chunk."""

    training: Training  # its config names the policy (or the padded program's members)
    state: Any  # the runs' TrainState, placed on the devices
    chunk: Callable  # the compiled chunk (donates its argument)
    compile_s: float  # initial state + trace + lower + XLA compile, as timed where it ran


def compile_program(args: argparse.Namespace, program: str) -> CompiledProgram:
    """Build one program (`protocol.programs`), its runs' initial state and its compiled
    chunk."""
    training, keys, flags = policy_program(args, program)
    start = time.perf_counter()
    init, chunk, _ = sharded_programs(training, keys)
    state = init(keys, *flags)
    chunk = compile_chunk(chunk, state)
    return CompiledProgram(training, state, chunk, time.perf_counter() - start)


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


def _block_slice(k: int, seeds: int) -> slice:
    return slice(k * seeds, (k + 1) * seeds)


def train_program(
    args: argparse.Namespace, compiled: CompiledProgram, compile_wait_s: float
) -> dict[str, tuple[dict, dict]]:
    """Every group of runs of one program (a policy, or a padded program of several) trained
    side by side. Returns, per policy, its curves and timings (JSON-ready) and, apart, its best
    actors per group (a padded program's cut to the policy's own outputs)."""
    training, state, chunk = compiled.training, compiled.state, compiled.chunk
    program = training.config.policy
    blocks = program_groups(args, program)
    by_policy = {p: [k for k, b in enumerate(blocks) if b[0] == p] for p in members(program)}
    compile_s = compiled.compile_s

    chunk_end_s = []
    for end in run_chunks(training, chunk, state):
        i, state = end.index, end.state  # chunk i records curve point i
        chunk_end_s.append(end.seconds)
        eval_steps, eval_returns = jax.device_get(
            (state.progress.eval_steps[:, : i + 1], state.progress.eval_returns[:, : i + 1])
        )
        returns = eval_returns[:, i].reshape(len(blocks), args.seeds).mean(axis=1)
        padded = len(by_policy) > 1
        means = ", ".join(
            f"{f'{policy} ' if padded else ''}{name} {r:7.1f}"
            for (policy, name, _), r in zip(blocks, returns, strict=True)
        )
        print(
            f"{program:>17} chunk {i + 1:3d}/{training.num_chunks} "
            f"{chunk_end_s[-1]:7.1f} s  eval: {means}",
            flush=True,
        )
        # what a cut-off run leaves behind: each policy's curves so far
        for policy, ks in by_policy.items():
            runs = np.concatenate([np.arange(args.seeds) + k * args.seeds for k in ks])
            partial = {
                "cost_functions": [blocks[k][1] for k in ks],
                "seeds": args.seeds,
                "num_envs": training.config.num_envs,
                "eval_every": args.eval_every,
                "compile_s": compile_s,
                "chunk_end_s": chunk_end_s,
                "eval_steps": eval_steps[runs].tolist(),
                "eval_returns": eval_returns[runs].tolist(),
            }
            (Path(args.out) / f"partial_{policy}.json").write_text(json.dumps(partial))
    progress = jax.device_get(state.progress)
    out = {}
    for policy, ks in by_policy.items():
        (Path(args.out) / f"partial_{policy}.json").unlink()
        out[policy] = _policy_result(args, policy, program, blocks, ks, progress)
        out[policy][0].update(
            compile_s=compile_s, compile_wait_s=compile_wait_s, chunk_end_s=chunk_end_s
        )
    return out


def _policy_result(
    args: argparse.Namespace, policy: str, program: str, blocks: list, ks: list, progress
) -> tuple[dict, dict]:
    """One policy's curves and best actors from its groups `ks` of a program's `blocks`."""
    cfg = train_config(args, policy)
    size = cfg.policy_spec.action_size
    out = {
        "policy": policy,
        "program": program,  # the program it trained in ("direct+structured": padded)
        "action_names": list(cfg.policy_spec.action_names),  # the actor's outputs, in order
        "config": dataclasses.asdict(cfg),
        "nonfinite_events": np.concatenate(
            [progress.nonfinite_events[_block_slice(k, args.seeds)] for k in ks]
        ).tolist(),
        "runs": {},
    }
    actors = {}
    for k in ks:
        _, name, group = blocks[k]
        part = _block_slice(k, args.seeds)
        # seeds x evaluations x outputs (the outputs of `action_names`)
        per_output = progress.eval_saturation_per_output[part][..., :size]
        out["runs"][name] = {
            "eval_steps": progress.eval_steps[part].tolist(),
            "eval_returns": progress.eval_returns[part].tolist(),
            # the share over the policy's own outputs (a padded program's others are unused)
            "eval_saturation": per_output.mean(axis=-1).tolist(),
            "eval_saturation_per_output": per_output.tolist(),
            "eval_mean_output": progress.eval_mean_output[part][..., :size].tolist(),
            "best_return": progress.best_return[part].tolist(),
            "early_stop": group.early_stop,
            "normalize_observations": group.normalize_observations,
            "changes": dict(group.changes),
        }
        actor = jax.tree.map(lambda x, part=part: x[part], progress.best_actor)
        actors[name] = td3.member_actor(actor, size) if "+" in program else actor
    return out, actors


def evaluate_policy(
    args: argparse.Namespace, result: dict, actors: dict, cfg: TrainConfig
) -> tuple[dict, dict]:
    """The disturbance test (torso push and all-body push) and gait run of the early-stop seeds
    (the other cost function's where only that one was trained), and of every variant group's
    seeds on its own settings, all in one program. Returns the default seeds' evaluation and
    variant group name -> its torso-push summary."""
    groups = run_groups(args, cfg.policy)
    default = "early_stop" if "early_stop" in result["runs"] else "no_early_stop"
    tested = [default] + [name for name, group in groups.items() if group.changes]
    base = default_run_settings(cfg, QuadrupedEnv(cfg.env))
    seeds = args.seeds
    settings = stacked_settings([groups[name] for name in tested], base, seeds).task
    params = jax.tree.map(lambda *x: jnp.concatenate(x), *[actors[name] for name in tested])
    variants = [evaluate.DisturbanceConfig(), evaluate.DisturbanceConfig(bodies="all")]
    start = time.perf_counter()
    torso, every_body = evaluate.run_test_variants(
        cfg.env, policy_function(cfg), params, variants, settings
    )
    seconds = time.perf_counter() - start

    def part(runs: dict, k: int) -> dict:
        seeds_k = slice(k * seeds, (k + 1) * seeds)
        return {
            "disturbance": jax.tree.map(lambda x: x[seeds_k], runs["disturbance"]),
            "gait": jax.tree.map(lambda x: x[seeds_k], runs["gait"]),
            "mass": runs["mass"],
        }

    first = part(torso, 0)
    evaluation = {
        "trained_with": default,
        "seconds": seconds,
        "torso": evaluate.summarize(first, variants[0]),
        "all_bodies": evaluate.summarize(part(every_body, 0), variants[1]),
        "rollout": {
            "time": first["disturbance"]["time"][0].tolist(),
            "desired_velocity": first["disturbance"]["desired_velocity"][0].tolist(),
            "forward_velocity": first["disturbance"]["forward_velocity"].tolist(),
            "fallen": first["disturbance"]["fallen"].tolist(),
            "gait_time": first["gait"]["time"][0].tolist(),
            "gait_joints": first["gait"]["joints"][0].tolist(),
        },
    }
    by_group = {
        name: {"torso": evaluate.summarize(part(torso, k), variants[0])}
        for k, name in enumerate(tested)
        if k > 0
    }
    return evaluation, by_group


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


def load_actors(path: Path) -> dict:
    """What `save_actors` wrote, back as policy -> cost function ->
    stacked actor parameters (nested dicts, a leading seed axis)."""
    try:
        with np.load(path) as arrays:
            flat = {name: arrays[name] for name in arrays.files}
    except (OSError, ValueError, zipfile.BadZipFile):
        raise ConfigError(f"{path} is not a readable .npz file") from None
    actors = {}
    for name, leaf in flat.items():
        policy, cost, keypath = (name.split("/", 2) + ["", ""])[:3]
        keys = re.findall(r"\['([^']*)'\]", keypath)
        if not keys or "".join(f"['{k}']" for k in keys) != keypath:
            raise ConfigError(f"{path} holds {name!r}, not a '<policy>/<cost>/<param path>' actor")
        node = actors.setdefault(policy, {}).setdefault(cost, {})
        for key in keys[:-1]:
            node = node.setdefault(key, {})
        node[keys[-1]] = leaf
    return actors


def study_meta(args: argparse.Namespace) -> dict:
    """What results.json records of the invocation: device, versions, protocol, command."""
    return {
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
        "gait": args.gait,
        "overlap_compile": args.overlap_compile,
        "programs": programs(args),
        "environment": environment_info(),  # versions, host, XLA_FLAGS
        "command": " ".join(sys.argv),
    }


def study_program(
    args: argparse.Namespace, compiled: CompiledProgram, compile_wait_s: float
) -> dict[str, tuple[dict, dict]]:
    """One program's part of the study: train it, then per policy tabulate its curves and
    evaluate its best actors. Returns policy -> its result (JSON-ready) and its best actors per
    cost function."""
    trained = train_program(args, compiled, compile_wait_s)
    for policy, (result, actors) in trained.items():
        result["table"] = {name: curve_table(result, name) for name in result["runs"]}
        cfg = train_config(args, policy)
        result["evaluation"], result["variant_evaluations"] = evaluate_policy(
            args, result, actors, cfg
        )
    return trained


def main(argv: Sequence[str] | None = None) -> None:
    """Train, evaluate, write the table, the JSON and the figures."""
    args = parse_args(argv)
    follow_environment()
    collect_less_often()
    out = Path(args.out)
    if args.replot:
        exit_unless_path_kind("--out", out)
        for path in args.replot.split(","):
            exit_unless_path_kind("--replot", path, "file")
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
            "--seeds and --total-steps for Table II's 10 x 3e5.",
            flush=True,
        )
    results = {"meta": study_meta(args), "policies": {}}
    wall = time.perf_counter()
    actors = {}
    compile_one = functools.partial(compile_program, args)
    for compiled, waited in compiled_in_turn(programs(args), compile_one, args.overlap_compile):
        for policy, (result, actors[policy]) in study_program(args, compiled, waited).items():
            # the policy's own envs per run (--num-envs, or its algorithm's default)
            result["meta"] = dict(results["meta"], num_envs=compiled.training.config.num_envs)
            results["policies"][policy] = result
        results["meta"]["wall_s"] = time.perf_counter() - wall
        save_actors(actors, out / "best_actors.npz")
        (out / "results.json").write_text(json.dumps(results))
    (out / "table2.md").write_text(markdown(results) + "\n")
    figures(results, out)
    print(markdown(results))
