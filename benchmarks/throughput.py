"""Simulation throughput of the MJX quadruped env versus batch size, against raw MJX and MuJoCo.

What it measures, in one run, for each batch size B:

1. raw MJX: `jax.jit(jax.vmap(scan of mjx.step))` on the env's own mjx.Model, ctrl held at zero,
   from the standing pose; physics steps/s.
2. our env, per policy (direct, structured, highly_structured, residual): `jax.jit` of a
   `lax.scan` over `jax.vmap(env.step)` with a fixed action (zeros for direct and structured, the
   trotting `planner.reference_action()` for highly structured, that trot with zero corrections
   for residual); control steps/s, physics steps/s
   (= control x substeps), ms per batched control step and the ratio env time per physics step /
   raw time per physics step (the overhead of decoding, reward, etc.; target <= 1.3 at B >= 4096).
3. native MuJoCo (float64, on the host CPU): `mujoco.rollout` over min(B, --native-max-batch)
   envs on all host cores (one MjData per thread), zero ctrl, the same physics steps per env.
   Once per run also a single-threaded Python loop of `mujoco.mj_step` and a one-thread rollout.
   The summary gives the ratio of the env's physics steps/s at the largest batch that ran to the
   best native all-cores rate.

Method: each jitted function is lowered and compiled ahead of time
(`jax.jit(f).lower(*args).compile()`, both times recorded), run once as a warm-up, then timed
`--repeats` times with `jax.block_until_ready` before each clock read; the median is reported.
Each call runs `--steps` control steps (`--steps` x `--substeps` physics steps) so per-call
overhead is amortised; every call starts from the same initial state. Batch sizes that fail (out
of memory, typically) are recorded with the error, and larger sizes of that benchmark are skipped.

Run (defaults depend on `jax.default_backend()`: batches 1..65536 and 100 steps on GPU, 1..256
and 20 steps on CPU):

    python benchmarks/throughput.py
    python benchmarks/throughput.py --batch-sizes 1,16 --steps 5 --repeats 2

The full results (config, versions, device, compile times, every repeat) go to `--out`
(default results/throughput.json, rewritten after every measurement so a cut-off run keeps what
it finished); a Markdown table is printed at the end.
"""

import argparse
import dataclasses
import gc
import json
import os
import statistics
import sys
from collections.abc import Callable, Sequence
from typing import Any

import mjx_quad  # noqa: F401  # isort: skip  (first: quiets mujoco-mjx's Warp lines)

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
from mujoco import mjx
from mujoco import rollout as mj_rollout

from mjx_quad.errors import exit_bad_input, exit_unless_path_kind
from mjx_quad.run.compilation_cache import follow_environment
from mjx_quad.run.measuring import (
    Timing,
    add_physics_arguments,
    comma_list,
    environment_info,
    error_record,
    fixed_action,
    log,
    physics_config,
    scan_steps,
    time_host,
    time_jitted,
    write_json,
)
from mjx_quad.sim.env import EnvConfig, QuadrupedEnv
from mjx_quad.sim.physics_backend import Physics

POLICY_NAMES = ("direct", "structured", "highly_structured", "residual")
GPU_BATCH_SIZES = (1, 16, 256, 4096, 16384, 65536)
CPU_BATCH_SIZES = (1, 16, 64, 256)
NATIVE_SINGLE_THREAD_STEPS = 10_000  # physics steps per timed single-threaded native call


# --------------------------------------------------------------------------------------------
# Command line


def parse_args(argv: Sequence[str] | None = None) -> argparse.Namespace:
    """Flags; batch sizes and steps default by backend, physics options from PhysicsConfig."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--batch-sizes", type=str, default="", help="comma list, e.g. 1,16,256")
    parser.add_argument("--steps", type=int, default=0, help="control steps per timed call")
    parser.add_argument("--repeats", type=int, default=5)
    add_physics_arguments(parser)
    parser.add_argument("--policies", type=str, default=",".join(POLICY_NAMES))
    parser.add_argument("--native-max-batch", type=int, default=1024, help="cap on native envs")
    parser.add_argument("--out", type=str, default="results/throughput.json")
    args = parser.parse_args(argv)
    gpu = jax.default_backend() == "gpu"
    if args.batch_sizes:
        args.batch_sizes = comma_list("--batch-sizes", args.batch_sizes)
    else:
        args.batch_sizes = list(GPU_BATCH_SIZES if gpu else CPU_BATCH_SIZES)
    args.steps = args.steps or (100 if gpu else 20)
    args.policies = comma_list("--policies", args.policies, POLICY_NAMES)
    if args.repeats < 1 or args.steps < 1 or args.native_max_batch < 1:
        exit_bad_input("--repeats, --steps and --native-max-batch must be positive")
    return args


# --------------------------------------------------------------------------------------------
# Timing helpers


def rates(timing: Timing, batch: int, control_steps: int, substeps: int) -> dict:
    """Throughput figures of one timing; control_steps = 0 for raw physics."""
    median = timing.median_s
    record = dataclasses.asdict(timing) | {"median_s": median}
    if control_steps:
        record["control_steps_per_s"] = batch * control_steps / median
        record["physics_steps_per_s"] = batch * control_steps * substeps / median
        record["ms_per_control_step"] = 1e3 * median / control_steps
    return record


# --------------------------------------------------------------------------------------------
# Raw MJX and env rollouts


def broadcast(tree: Any, batch: int) -> Any:
    """A pytree with a new leading batch axis (copies of one env)."""
    return jax.tree.map(lambda x: jnp.array(jnp.broadcast_to(x, (batch, *jnp.shape(x)))), tree)


def raw_mjx_rollout(physics: Physics, physics_steps: int) -> Callable:
    """vmap over envs of a scan of `physics_steps` physics steps (`mjx.step` under the env's
    implementation) with ctrl held."""

    def one_env(data: mjx.Data) -> mjx.Data:
        def body(d: mjx.Data, _: None) -> tuple[mjx.Data, None]:
            return physics.step(d), None

        return jax.lax.scan(body, data, None, length=physics_steps)[0]

    return jax.vmap(one_env)


def measure_raw(env: QuadrupedEnv, batch: int, args: argparse.Namespace) -> dict:
    """Raw MJX physics steps/s at one batch size."""
    physics_steps = args.steps * args.substeps
    data = env.reset(jax.random.PRNGKey(0)).data
    data = broadcast(data.replace(ctrl=jnp.zeros_like(data.ctrl)), batch)
    timing = time_jitted(raw_mjx_rollout(env.physics, physics_steps), (data,), args.repeats)
    record = rates(timing, batch, 0, args.substeps)
    record["physics_steps_per_s"] = batch * physics_steps / timing.median_s
    record["us_per_physics_step"] = 1e6 * timing.median_s / physics_steps
    return record


def measure_env(env: QuadrupedEnv, batch: int, args: argparse.Namespace) -> dict:
    """Our env's control and physics steps/s at one batch size."""
    keys = jax.random.split(jax.random.PRNGKey(0), batch)
    state = jax.jit(jax.vmap(env.reset))(keys)
    action = broadcast(fixed_action(env.config.policy), batch)
    timing = time_jitted(scan_steps(jax.vmap(env.step), args.steps), (state, action), args.repeats)
    record = rates(timing, batch, args.steps, args.substeps)
    record["us_per_physics_step"] = 1e6 * timing.median_s / (args.steps * args.substeps)
    return record


# --------------------------------------------------------------------------------------------
# Native MuJoCo


def native_initial_state(mj_model: mujoco.MjModel) -> np.ndarray:
    """The standing keyframe as a full physics state vector, ctrl zero."""
    data = mujoco.MjData(mj_model)
    mujoco.mj_resetDataKeyframe(mj_model, data, mj_model.key("stand").id)
    data.ctrl[:] = 0.0
    mujoco.mj_forward(mj_model, data)
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    state = np.empty(mujoco.mj_stateSize(mj_model, spec))
    mujoco.mj_getState(mj_model, data, state, spec)
    return state


def measure_native_rollout(
    mj_model: mujoco.MjModel, nbatch: int, nstep: int, nthread: int, repeats: int
) -> dict:
    """mujoco.rollout of nbatch envs x nstep physics steps on nthread threads (0 = caller's)."""
    state0 = native_initial_state(mj_model)
    initial = np.tile(state0, (nbatch, 1))
    control = np.zeros((nbatch, nstep, mj_model.nu))
    states = np.empty((nbatch, nstep, state0.size))
    sensors = np.empty((nbatch, nstep, mj_model.nsensordata))
    models = [mj_model] * nbatch
    datas = [mujoco.MjData(mj_model) for _ in range(max(nthread, 1))]
    with mj_rollout.Rollout(nthread=nthread) as pool:

        def call() -> None:
            pool.rollout(
                models,
                datas,
                initial,
                control,
                control_spec=mujoco.mjtState.mjSTATE_CTRL.value,
                skip_checks=True,
                nstep=nstep,
                state=states,
                sensordata=sensors,
            )

        warmup_s, repeats_s = time_host(call, repeats)
    median = statistics.median(repeats_s)
    return {
        "nbatch": nbatch,
        "nstep": nstep,
        "nthread": nthread,
        "warmup_s": warmup_s,
        "repeats_s": repeats_s,
        "median_s": median,
        "physics_steps_per_s": nbatch * nstep / median,
    }


def measure_native_single(mj_model: mujoco.MjModel, nsteps: int, repeats: int) -> dict:
    """A single-threaded Python loop of mujoco.mj_step from the standing pose, ctrl zero."""
    data = mujoco.MjData(mj_model)
    state0 = native_initial_state(mj_model)
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS

    def call() -> None:
        mujoco.mj_setState(mj_model, data, state0, spec)
        for _ in range(nsteps):
            mujoco.mj_step(mj_model, data)

    warmup_s, repeats_s = time_host(call, repeats)
    median = statistics.median(repeats_s)
    return {
        "nsteps": nsteps,
        "warmup_s": warmup_s,
        "repeats_s": repeats_s,
        "median_s": median,
        "physics_steps_per_s": nsteps / median,
    }


# --------------------------------------------------------------------------------------------
# Orchestration


def guarded(name: str, failed_at: dict[str, int], batch: int, fn: Callable[[], dict]) -> dict:
    """Run one measurement; record an error instead of raising; skip sizes above an OOM."""
    if name in failed_at:
        return {"skipped": f"out of memory at batch {failed_at[name]}"}
    try:
        record = fn()
    except Exception as err:  # an OOM or XLA failure must not end the whole benchmark
        record = error_record(err)
        if record["oom"]:
            failed_at[name] = batch
        log(f"  {name:<18} B={batch:<6} FAILED {record['error'][:160]}")
    finally:
        gc.collect()
    return record


def measure_batch(
    batch: int,
    envs: dict[str, QuadrupedEnv],
    args: argparse.Namespace,
    failed_at: dict[str, int],
) -> dict:
    """Raw MJX, every env policy and native MuJoCo at one batch size."""
    first = next(iter(envs.values()))
    entry: dict[str, Any] = {"batch": batch}
    entry["raw_mjx"] = guarded("raw_mjx", failed_at, batch, lambda: measure_raw(first, batch, args))
    raw = entry["raw_mjx"]
    if "median_s" in raw:
        log(
            f"  raw_mjx            B={batch:<6} {raw['physics_steps_per_s']:>12.4g} phys/s  "
            f"(lower {raw['lower_s']:.1f}s, compile {raw['compile_s']:.1f}s)"
        )
    entry["env"] = {}
    for name, env in envs.items():
        record = guarded(name, failed_at, batch, lambda env=env: measure_env(env, batch, args))
        if "median_s" in record and "median_s" in raw:
            record["ratio_to_raw"] = record["median_s"] / raw["median_s"]
        entry["env"][name] = record
        if "median_s" in record:
            log(
                f"  {name:<18} B={batch:<6} {record['control_steps_per_s']:>12.4g} ctrl/s "
                f"{record['physics_steps_per_s']:>12.4g} phys/s "
                f"{record['ms_per_control_step']:.3f} ms/ctrl  "
                f"x raw {record.get('ratio_to_raw', float('nan')):.2f}  "
                f"(lower {record['lower_s']:.1f}s, compile {record['compile_s']:.1f}s)"
            )
    nbatch = min(batch, args.native_max_batch)
    entry["native_all_cores"] = guarded(
        "native",
        failed_at,
        batch,
        lambda: measure_native_rollout(
            first.mj_model, nbatch, args.steps * args.substeps, os.cpu_count() or 1, args.repeats
        ),
    )
    native = entry["native_all_cores"]
    if "median_s" in native:
        log(
            f"  native rollout     B={nbatch:<6} {native['physics_steps_per_s']:>12.4g} phys/s "
            f"({native['nthread']} threads)"
        )
    return entry


def summarize(results: dict) -> dict:
    """Env-vs-native ratios at the largest batch each benchmark finished."""
    natives = [b["native_all_cores"] for b in results["batches"]]
    best_native = max(
        (n["physics_steps_per_s"] for n in natives if "median_s" in n), default=float("nan")
    )
    summary: dict[str, Any] = {"native_all_cores_best_physics_steps_per_s": best_native}
    names = ["raw_mjx", *results["config"]["policies"]]
    for name in names:
        done = [
            (b["batch"], b["raw_mjx"] if name == "raw_mjx" else b["env"][name])
            for b in results["batches"]
        ]
        done = [(batch, r) for batch, r in done if "median_s" in r]
        if not done:
            continue
        batch, record = done[-1]
        summary[name] = {
            "largest_batch": batch,
            "physics_steps_per_s": record["physics_steps_per_s"],
            "ratio_to_native_all_cores": record["physics_steps_per_s"] / best_native,
        }
        if "ratio_to_raw" in record:
            summary[name]["ratio_to_raw"] = record["ratio_to_raw"]
    return summary


def _fmt(record: dict, key: str, spec: str = ".3g") -> str:
    return format(record[key], spec) if key in record else ("OOM" if record.get("oom") else "-")


def markdown_table(results: dict) -> str:
    """Batch, raw physics steps/s, each policy's ctrl steps/s, ms/ctrl step, ratio, native."""
    policies = results["config"]["policies"]
    header = ["batch", "raw MJX phys/s"]
    for name in policies:
        header += [f"{name} ctrl/s", f"{name} ms/ctrl", f"{name} x raw"]
    header += ["native phys/s (all cores)"]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for entry in results["batches"]:
        row = [str(entry["batch"]), _fmt(entry["raw_mjx"], "physics_steps_per_s")]
        for name in policies:
            record = entry["env"][name]
            row += [
                _fmt(record, "control_steps_per_s"),
                _fmt(record, "ms_per_control_step", ".3f"),
                _fmt(record, "ratio_to_raw", ".2f"),
            ]
        row.append(_fmt(entry["native_all_cores"], "physics_steps_per_s"))
        lines.append("| " + " | ".join(row) + " |")
    single = results.get("native_single_thread", {})
    one = results.get("native_rollout_one_thread", {})
    lines.append("")
    lines.append(
        f"Native single thread: mj_step loop {_fmt(single, 'physics_steps_per_s')} phys/s, "
        f"rollout(1 thread) {_fmt(one, 'physics_steps_per_s')} phys/s."
    )
    summary = results.get("summary", {})
    for name in results["config"]["policies"]:
        if name in summary:
            s = summary[name]
            lines.append(
                f"{name} at B={s['largest_batch']}: {s['physics_steps_per_s']:.3g} phys/s = "
                f"{s['ratio_to_native_all_cores']:.2f} x native all cores "
                f"({summary['native_all_cores_best_physics_steps_per_s']:.3g} phys/s)."
            )
    return "\n".join(lines)


def run(args: argparse.Namespace) -> dict:
    """The whole benchmark; returns the results (also written to args.out as it goes)."""
    info = environment_info()
    log(
        f"device: {info['device']['device_kind']} ({info['device']['backend']}), "
        f"jax {info['versions']['jax']}, mujoco {info['versions']['mujoco']}, "
        f"mujoco-mjx {info['versions']['mujoco_mjx']}, host cores {os.cpu_count()}"
    )
    physics = physics_config(args)
    config = vars(args) | {"control_dt": physics.control_dt}
    log(f"config: {json.dumps(config)}")
    results: dict[str, Any] = {**info, "config": config, "batches": []}
    envs = {name: QuadrupedEnv(EnvConfig(policy=name, physics=physics)) for name in args.policies}
    mj_model = next(iter(envs.values())).mj_model
    single = measure_native_single(mj_model, NATIVE_SINGLE_THREAD_STEPS, args.repeats)
    results["native_single_thread"] = single
    one = measure_native_rollout(mj_model, 1, NATIVE_SINGLE_THREAD_STEPS, 0, args.repeats)
    results["native_rollout_one_thread"] = one
    log(
        f"native single thread: mj_step loop {single['physics_steps_per_s']:.4g} phys/s, "
        f"rollout {one['physics_steps_per_s']:.4g} phys/s"
    )
    failed_at: dict[str, int] = {}
    for batch in args.batch_sizes:
        log(f"batch {batch}:")
        results["batches"].append(measure_batch(batch, envs, args, failed_at))
        results["summary"] = summarize(results)
        write_json(results, args.out)
    return results


def main(argv: Sequence[str] | None = None) -> None:
    """Parse flags, run, print the table, write the JSON."""
    args = parse_args(argv)
    exit_unless_path_kind("--out", args.out, "file")
    follow_environment()
    results = run(args)
    write_json(results, args.out)
    log(f"\nresults written to {args.out}\n")
    log(markdown_table(results))


if __name__ == "__main__":
    main(sys.argv[1:])
