"""What every benchmark shares: the physics and comma-list flags and a --help that gives
defaults, the fixed action a policy is stepped with and a scan of steps under it, timing a
jitted call, the record of the versions, device and host beside each result, and writing
results as JSON."""

import argparse
import dataclasses
import json
import os
import platform
import statistics
import time
from collections.abc import Callable, Sequence
from importlib import metadata
from pathlib import Path
from typing import Any

import jax
import jax.numpy as jnp
import mujoco
import numpy as np

from mjx_quad.errors import exit_bad_input, exit_unless_path_kind
from mjx_quad.sim import policies, robot
from mjx_quad.sim.controllers import planner
from mjx_quad.sim.physics_backend import IMPLS

OOM_MARKERS = ("RESOURCE_EXHAUSTED", "out of memory", "Out of memory", "OOM")


class DefaultsShown(argparse.ArgumentDefaultsHelpFormatter):
    """--help gives each flag's default, where it has one its help does not already name."""

    def _get_help_string(self, action: argparse.Action) -> str:
        unset = action.default is None or action.default is False or action.default == ""
        if unset or "default" in (action.help or ""):
            return action.help
        return super()._get_help_string(action)


def add_physics_arguments(parser: argparse.ArgumentParser) -> None:
    """--physics-dt, --substeps, --solver-iterations, --ls-iterations, --implicit-damping,
    --physics-impl and --xml-path, with PhysicsConfig's defaults."""
    default = robot.PhysicsConfig()
    parser.add_argument("--physics-dt", type=float, default=default.physics_dt, help="time step, s")
    parser.add_argument(
        "--substeps", type=int, default=default.substeps, help="physics steps per control step"
    )
    parser.add_argument(
        "--solver-iterations",
        type=int,
        default=default.solver_iterations,
        help="the constraint solver's iterations",
    )
    parser.add_argument(
        "--ls-iterations",
        type=int,
        default=default.ls_iterations,
        help="the solver's line-search iterations",
    )
    parser.add_argument(
        "--implicit-damping", action="store_true", help="torque law damping integrated implicitly"
    )
    parser.add_argument(
        "--physics-impl",
        choices=IMPLS,
        default=default.impl,
        help="MJX's step: auto (Warp on a CUDA GPU where warp-lang imports), jax or warp",
    )
    parser.add_argument("--xml-path", default="", help="robot XML (default: the packaged one)")


def physics_config(args: argparse.Namespace) -> robot.PhysicsConfig:
    """The PhysicsConfig the flags describe; a bad value exits 2 with one sentence."""
    problems = [
        (args.physics_dt > 0, f"--physics-dt must be positive, got {args.physics_dt}"),
        (args.substeps >= 1, f"--substeps must be at least 1, got {args.substeps}"),
        (args.solver_iterations >= 1, "--solver-iterations must be at least 1"),
        (args.ls_iterations >= 1, "--ls-iterations must be at least 1"),
    ]
    for ok, message in problems:
        if not ok:
            exit_bad_input(message)
    if args.xml_path:
        exit_unless_path_kind("--xml-path", args.xml_path, "file")
    return robot.PhysicsConfig(
        xml_path=args.xml_path,
        physics_dt=args.physics_dt,
        substeps=args.substeps,
        solver_iterations=args.solver_iterations,
        ls_iterations=args.ls_iterations,
        implicit_damping=args.implicit_damping,
        impl=args.physics_impl,
    )


def comma_list(flag: str, text: str, choices: Sequence[str] | None = None) -> list:
    """The items of the comma-list flag `flag`: positive integers, or names from `choices` where
    given. An empty, malformed or unknown item ends the program with one sentence."""
    items = [item.strip() for item in text.split(",")]
    if choices is not None:
        unknown = [item for item in items if item not in choices]
        if unknown:
            exit_bad_input(f"{flag}: unknown {unknown[0]!r}; choose from {', '.join(choices)}")
        return items
    if not all(item.isdigit() and int(item) > 0 for item in items):
        exit_bad_input(f"{flag} {text!r}: write a comma list of positive integers")
    return [int(item) for item in items]


@dataclasses.dataclass
class Timing:
    """Compile and run times of one jitted function at one batch size (seconds)."""

    lower_s: float
    compile_s: float
    warmup_s: float
    repeats_s: list[float]

    @property
    def median_s(self) -> float:
        """Median of the timed repeats."""
        return statistics.median(self.repeats_s)


def fixed_action(policy: str) -> jnp.ndarray:
    """The constant action a policy's step is timed with: the trot (highly structured), the
    policy's initial action where it has one (the residual's: that trot, no corrections), zeros
    otherwise (direct: no torque; structured: mid-range targets and gains)."""
    if policy == "highly_structured":
        return planner.reference_action()
    chosen = policies.get_policy(policy)
    if chosen.initial_action is not None:
        return jnp.asarray(chosen.initial_action())
    return jnp.zeros(chosen.action_size)


def scan_steps(step: Callable, steps: int) -> Callable:
    """(state, action) -> the state after `steps` applications of `step(state, action)`."""

    def run(state: Any, action: jnp.ndarray) -> Any:
        return jax.lax.scan(lambda s, _: (step(s, action), None), state, None, length=steps)[0]

    return run


def time_jitted(
    fn: Callable, args: tuple, repeats: int, on_compiled: Callable | None = None
) -> Timing:
    """Lower and compile fn ahead of time, warm up once, then time `repeats` calls;
    `on_compiled`, where given, is handed the compiled program (to read its HLO, say)."""
    start = time.perf_counter()
    lowered = jax.jit(fn).lower(*args)
    lower_s = time.perf_counter() - start
    start = time.perf_counter()
    compiled = lowered.compile()
    compile_s = time.perf_counter() - start
    if on_compiled is not None:
        on_compiled(compiled)
    start = time.perf_counter()
    jax.block_until_ready(compiled(*args))
    warmup_s = time.perf_counter() - start
    repeats_s = []
    for _ in range(repeats):
        jax.block_until_ready(args)
        start = time.perf_counter()
        out = compiled(*args)
        jax.block_until_ready(out)
        repeats_s.append(time.perf_counter() - start)
        del out
    return Timing(lower_s, compile_s, warmup_s, repeats_s)


def time_host(fn: Callable[[], Any], repeats: int) -> tuple[float, list[float]]:
    """Warm-up time and `repeats` timed calls of a host (non-JAX) function."""
    start = time.perf_counter()
    fn()
    warmup_s = time.perf_counter() - start
    repeats_s = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        repeats_s.append(time.perf_counter() - start)
    return warmup_s, repeats_s


def error_record(err: Exception) -> dict:
    """What a failed measurement leaves in the results."""
    text = str(err).strip()
    first = text.splitlines()[0] if text else ""
    return {
        "error": f"{type(err).__name__}: {first[:500]}",
        "oom": any(marker in text for marker in OOM_MARKERS) or isinstance(err, MemoryError),
    }


def cpu_model() -> str:
    """The host CPU's model name, where /proc/cpuinfo tells it."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def environment_info() -> dict:
    """Versions, device and host, recorded with the results."""
    device = jax.devices()[0]
    return {
        "versions": {
            "python": platform.python_version(),
            "jax": jax.__version__,
            "jaxlib": _package_version("jaxlib"),
            "mujoco": mujoco.__version__,
            "mujoco_mjx": _package_version("mujoco-mjx"),
            "numpy": np.__version__,
        },
        "device": {
            "backend": jax.default_backend(),
            "device_kind": device.device_kind,
            "device_count": jax.device_count(),
        },
        "host": {
            "cpu_count": os.cpu_count(),
            "cpu_model": cpu_model(),
            "platform": platform.platform(),
            "JAX_DEFAULT_MATMUL_PRECISION": os.environ.get("JAX_DEFAULT_MATMUL_PRECISION"),
            "XLA_FLAGS": os.environ.get("XLA_FLAGS"),
            "compilation_cache_dir": jax.config.jax_compilation_cache_dir,
        },
    }


def _package_version(name: str) -> str | None:
    try:
        return metadata.version(name)
    except metadata.PackageNotFoundError:
        return None


def write_json(results: dict, path: str) -> None:
    """Write the results (atomically, so a cut-off run leaves a readable file)."""
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_suffix(out.suffix + ".tmp")
    tmp.write_text(json.dumps(results, indent=2))
    tmp.replace(out)


def log(message: str) -> None:
    """Progress line, flushed at once."""
    print(message, flush=True)
