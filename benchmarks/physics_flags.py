"""`robot.PhysicsConfig` as command-line flags, shared by every benchmark script.

Import it as `benchmarks.physics_flags` after the repository root is on `sys.path` (each script
puts it there), so it also loads when a test imports a script by path.
"""

import argparse

from mjx_quad import robot
from mjx_quad.cli_config import exit_bad_input


def add_physics_arguments(parser: argparse.ArgumentParser) -> None:
    """--physics-dt, --substeps, --solver-iterations, --ls-iterations, --implicit-damping and
    --xml-path, with PhysicsConfig's defaults."""
    default = robot.PhysicsConfig()
    parser.add_argument("--physics-dt", type=float, default=default.physics_dt, help="s")
    parser.add_argument(
        "--substeps", type=int, default=default.substeps, help="physics steps per control step"
    )
    parser.add_argument("--solver-iterations", type=int, default=default.solver_iterations)
    parser.add_argument("--ls-iterations", type=int, default=default.ls_iterations)
    parser.add_argument(
        "--implicit-damping", action="store_true", help="torque law damping integrated implicitly"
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
    return robot.PhysicsConfig(
        xml_path=args.xml_path,
        physics_dt=args.physics_dt,
        substeps=args.substeps,
        solver_iterations=args.solver_iterations,
        ls_iterations=args.ls_iterations,
        implicit_damping=args.implicit_damping,
    )
