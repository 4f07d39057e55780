"""Table II's protocol: the flags, the training config of each policy, and its groups of runs
(cost functions, observation normalization, variants of single settings) in one vmapped
program: the groups differ only in traced values, so a variant costs no second program."""

import argparse
import dataclasses
from collections.abc import Sequence

import jax
import jax.numpy as jnp

from mjx_quad.analysis.study.variants import VARIANT_SETTINGS, parse_variants
from mjx_quad.errors import ConfigError, check_path_kind, exit_bad_input
from mjx_quad.learn.agents.one_step_ddpg import OneStepDDPGConfig
from mjx_quad.learn.agents.td3 import TD3Config
from mjx_quad.learn.algorithms import algorithm_of
from mjx_quad.learn.config import NETWORK_PRECISIONS, TrainConfig
from mjx_quad.learn.loops.common import RunSettings, default_run_settings
from mjx_quad.learn.make_train import Training, make_train, seed_keys
from mjx_quad.run.measuring import DefaultsShown, add_physics_arguments, physics_config
from mjx_quad.run.validation import updates_problem, validate
from mjx_quad.sim import physics_backend
from mjx_quad.sim.controllers import planner
from mjx_quad.sim.env import TaskConfig
from mjx_quad.sim.policies import PLANNER_POLICIES, STRUCTURED_BOX_NAMES

PAPER_POLICIES = ("direct", "structured", "highly_structured")  # --policies' default
POLICIES = (*PAPER_POLICIES, "residual")  # residual: the paper's trot planner plus TD3 corrections

COST_FUNCTIONS = {"no_early_stop": False, "early_stop": True}

GPU_DEFAULTS = {"seeds": 10, "total_steps": 300_000}

CPU_DEFAULTS = {"seeds": 2, "total_steps": 15_000}

# envs per run where --num-envs is not given: TD3 at the paper's one, one-step DDPG with 10
# episodes in parallel (docs/RESULTS.md's Table II)
DEFAULT_NUM_ENVS = {"td3": 1, "one_step_ddpg": 10}

# the networks at TF32 (the physics at highest): the precision of docs/RESULTS.md's runs
STUDY_MATMUL_PRECISION = "tensorfloat32"


def add_matmul_precision_argument(
    p: argparse.ArgumentParser, default: str = TrainConfig.matmul_precision
) -> None:
    """--matmul-precision: the networks' matmul precision (`TrainConfig.matmul_precision`)."""
    p.add_argument(
        "--matmul-precision",
        default=default,
        choices=tuple(NETWORK_PRECISIONS),
        help="the networks' matmul precision (the physics runs at highest)",
    )


def _add_program_arguments(p: argparse.ArgumentParser) -> None:
    """How the policies' programs are laid out and compiled."""
    p.add_argument(
        "--separate-programs",
        action="store_true",
        help="train the direct and structured policies in a program each (default: one padded "
        "program holds both)",
    )
    p.add_argument(
        "--overlap-compile",
        action="store_true",
        help="compile the next program while the current one trains (MJX-JAX only)",
    )


def _by_backend(name: str) -> str:
    return f"default: {GPU_DEFAULTS[name]:g} on a GPU, {CPU_DEFAULTS[name]:g} on the CPU"


def _add_budget_arguments(p: argparse.ArgumentParser) -> None:
    """Seeds, env steps and envs per run."""
    p.add_argument(
        "--seeds",
        type=int,
        default=None,
        help=f"seeds per policy and cost function ({_by_backend('seeds')})",
    )
    p.add_argument(
        "--total-steps",
        type=float,
        default=None,
        help=f"env steps per run ({_by_backend('total_steps')})",
    )
    p.add_argument(
        "--num-envs",
        type=int,
        default=None,
        help="parallel envs per run (default: TD3 1, the paper's; one-step DDPG 10)",
    )


def parser(add_help: bool = True) -> argparse.ArgumentParser:
    """The flags (`benchmarks/compile_time.py` builds on them)."""
    p = argparse.ArgumentParser(
        description="The paper's Table II and Figures 3-5: train, evaluate, tabulate, plot.",
        add_help=add_help,
        formatter_class=DefaultsShown,
    )
    p.add_argument("--policies", default=",".join(PAPER_POLICIES), help="comma list")
    _add_budget_arguments(p)
    p.add_argument("--updates-per-step", type=float, default=1.0, help="update-to-data ratio")
    p.add_argument(
        "--batch-size", type=int, default=TD3Config.batch_size, help="minibatch per update"
    )
    p.add_argument("--eval-every", type=int, default=5000, help="env steps between evaluations")
    p.add_argument(
        "--cost-functions",
        default="both",
        choices=("both", *COST_FUNCTIONS),
        help="the terminations trained: both, or one (Table II's two columns)",
    )
    p.add_argument(
        "--observations",
        default="normalized",
        choices=("normalized", "raw"),
        help="TD3 policies: what the networks see (td3.normalize_observations)",
    )
    p.add_argument(
        "--compare-normalization",
        action="store_true",
        help="TD3 policies: also --seeds early-stop runs with the other normalization setting",
    )
    p.add_argument(
        "--structured-box",
        default=TaskConfig.structured_box,
        choices=STRUCTURED_BOX_NAMES,
        help="structured policy: its action box (task.structured_box)",
    )
    p.add_argument(
        "--exploration-noise",
        type=float,
        default=TD3Config.exploration_noise,
        help="TD3 policies: the action noise std (td3.exploration_noise)",
    )
    p.add_argument(
        "--energy-weight",
        type=float,
        default=TaskConfig.energy_weight,
        help="reward -= weight * sum |tau * qd| (task.energy_weight; authors' code: 1e-4)",
    )
    p.add_argument(
        "--variants",
        default="",
        help="comma list of setting=value, each --seeds more early-stop runs in the same "
        "program with that one setting changed: box=stable|wide (structured), noise=<std> "
        "(TD3), damping=explicit|implicit, energy=<weight>; a policy skips the others' settings",
    )
    add_matmul_precision_argument(p, STUDY_MATMUL_PRECISION)
    add_physics_arguments(p)
    p.add_argument(
        "--episode-steps",
        type=int,
        default=TaskConfig().episode_steps,
        help="control steps per episode",
    )
    p.add_argument(
        "--gait",
        default=TaskConfig().gait,
        choices=planner.GAIT_NAMES,
        help="highly structured only: the planner's gait (learned: the offsets are actions)",
    )
    p.add_argument("--seed", type=int, default=0, help="base PRNG seed")
    p.add_argument("--out", default="results/rise_steps", help="output folder")
    p.add_argument("--replot", default="", help="results.json of an earlier run: redraw only")
    _add_program_arguments(p)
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


def num_envs(args: argparse.Namespace, policy: str) -> int:
    """The envs per run of `policy`: --num-envs, or its algorithm's default."""
    if args.num_envs is not None:
        return args.num_envs
    return DEFAULT_NUM_ENVS[algorithm_of(policy)]


def check_args(args: argparse.Namespace) -> None:
    """One clear sentence and exit code 2 for a bad flag: the study's own checks of its flags,
    then the command line's validation of each policy's config (`train_config`)."""
    physics = physics_config(args)  # exits on a bad physics flag (--xml-path a folder, say)
    unknown = [p for p in args.policies.split(",") if p not in POLICIES]
    problems = []
    if unknown:
        problems.append(f"unknown policy {unknown[0]!r}: choose from {', '.join(POLICIES)}")
    if args.seeds < 1:
        problems.append("--seeds must be at least 1")
    for n in sorted({num_envs(args, p) for p in args.policies.split(",") if p in POLICIES}):
        if n < 1 or args.eval_every % n:
            problems.append("--num-envs must be positive and divide --eval-every")
        flags = ("--updates-per-step", "--num-envs")
        if (problem := updates_problem(args.updates_per_step, n, flags)) is not None:
            problems.append(problem)
    if args.batch_size < 1:
        problems.append("--batch-size must be at least 1")
    if args.total_steps < args.eval_every:
        problems.append("--total-steps must be at least --eval-every")
    if args.gait != TaskConfig().gait and not set(args.policies.split(",")) <= set(
        PLANNER_POLICIES
    ):
        problems.append("--gait is the planner's: pass it with highly_structured or residual only")
    if args.overlap_compile and _runs_warp(physics):
        problems.append(
            "--overlap-compile cannot run under MJX-Warp (the next program's set-up on the "
            "compile thread breaks the running program's CUDA graph capture): drop it or pass "
            "--physics-impl jax"
        )
    if args.exploration_noise < 0:
        problems.append("--exploration-noise must not be negative")
    try:
        variants = parse_variants(args.variants)
    except ValueError as err:
        problems.append(str(err))
    else:
        damping = any(setting == "damping" for setting, _ in variants)
        if damping and args.substeps > 1 and not args.implicit_damping:
            problems.append("a damping variant needs --substeps 1 (the law once per step)")
    try:
        check_path_kind("--out", args.out)
    except ConfigError as err:
        problems.append(str(err))
    if problems:
        exit_bad_input(problems[0])
    for name in [*args.policies.split(","), *programs(args)]:
        try:
            train_config(args, name)
        except ConfigError as err:
            exit_bad_input(err)


def _runs_warp(physics) -> bool:
    """The study's programs would step MJX-Warp (a bad impl is the config checks' to report)."""
    try:
        return physics_backend.resolve_impl(physics.impl, physics.implicit_damping) == "warp"
    except ValueError:
        return False


# the policies one padded program trains side by side unless --separate-programs
PADDED_TD3 = ("direct", "structured")


def programs(args: argparse.Namespace) -> list[str]:
    """The programs this invocation trains, in turn: a policy each, except that the direct and
    structured policies share one padded program ("direct+structured", `policies.padded_policy`)
    where both are asked for and --separate-programs is not."""
    policies = args.policies.split(",")
    if args.separate_programs or not set(PADDED_TD3) <= set(policies):
        return policies
    first = min(policies.index(p) for p in PADDED_TD3)
    rest = [p for p in policies if p not in PADDED_TD3]
    return [*rest[:first], "+".join(PADDED_TD3), *rest[first:]]


def members(program: str) -> list[str]:
    """The policies a program trains, in its member order."""
    return program.split("+")


def policy_variants(args: argparse.Namespace, policy: str) -> list[tuple[str, str]]:
    """The --variants that concern `policy`."""
    variants = parse_variants(args.variants)
    return [(s, v) for s, v in variants if policy in VARIANT_SETTINGS[s].policies]


def train_config(args: argparse.Namespace, policy: str) -> TrainConfig:
    """The training run of one policy (the early_stop field is overridden per run), validated
    as the command line validates (`validation.validate`: a bad value is a ConfigError)."""
    physics = physics_config(args)
    if any(setting == "damping" for setting, _ in policy_variants(args, policy)):
        physics = dataclasses.replace(physics, mixed_damping=True)
    cfg = TrainConfig(
        policy=policy,
        seeds=args.seeds,
        seed=args.seed,
        total_steps=args.total_steps,
        num_envs=num_envs(args, policy),
        updates_per_step=args.updates_per_step,
        matmul_precision=args.matmul_precision,
        **_hyperparameters(args, policy),
        eval_every=args.eval_every,
        task=TaskConfig(
            episode_steps=args.episode_steps,
            gait=args.gait,
            energy_weight=args.energy_weight,
            structured_box=args.structured_box if "structured" in members(policy) else "stable",
        ),
        physics=physics,
        progress=False,
    )
    return validate(cfg)


def _hyperparameters(args: argparse.Namespace, policy: str) -> dict:
    """The `td3` or `ddpg` field of the policy's algorithm, with the study's settings."""
    if policy == "highly_structured":
        return {"ddpg": OneStepDDPGConfig(batch_size=args.batch_size)}
    return {
        "td3": TD3Config(
            batch_size=args.batch_size,
            normalize_observations=args.observations == "normalized",
            exploration_noise=args.exploration_noise,
        )
    }


def cost_functions(args: argparse.Namespace) -> dict[str, bool]:
    """The cost functions this invocation trains."""
    if args.cost_functions == "both":
        return COST_FUNCTIONS
    return {args.cost_functions: COST_FUNCTIONS[args.cost_functions]}


@dataclasses.dataclass(frozen=True)
class RunGroup:
    """One group of `--seeds` runs in a policy's program."""

    early_stop: bool  # its cost function
    normalize_observations: bool  # TD3: the networks see normalized observations
    changes: tuple[tuple[str, str], ...] = ()  # (setting, value) of --variants it changes
    member: int = 0  # in a padded program, the index of the policy it trains

    def settings(self, base: RunSettings) -> RunSettings:
        """The program's default settings with this group's changes."""
        for setting, value in self.changes:
            variant = VARIANT_SETTINGS[setting]
            base = variant.apply(base, variant.parse(value))
        return base.replace(task=base.task.replace(policy_member=jnp.int32(self.member)))


def stacked_settings(groups: Sequence[RunGroup], base: RunSettings, seeds: int) -> RunSettings:
    """The settings of every run of `groups` in order, `seeds` runs each (a leading run axis)."""
    per_group = [group.settings(base) for group in groups]
    return jax.tree.map(lambda *leaves: jnp.repeat(jnp.stack(leaves), seeds, axis=0), *per_group)


def run_groups(args: argparse.Namespace, policy: str) -> dict[str, RunGroup]:
    """name -> group of `--seeds` runs in one policy's program: the cost functions, then with
    `--compare-normalization` (TD3 policies) early-stop runs with the other normalization
    setting, then one early-stop group per --variants item that concerns the policy."""
    normalize = train_config(args, policy).td3.normalize_observations
    groups = {name: RunGroup(flag, normalize) for name, flag in cost_functions(args).items()}
    if args.compare_normalization and policy != "highly_structured":
        groups[f"early_stop_{'raw' if normalize else 'normalized'}"] = RunGroup(True, not normalize)
    for setting, value in policy_variants(args, policy):
        groups[f"early_stop_{setting}_{value}"] = RunGroup(True, normalize, ((setting, value),))
    return groups


def program_groups(args: argparse.Namespace, program: str) -> list[tuple[str, str, RunGroup]]:
    """(policy, group name, group) of every group of `--seeds` runs in a program, in order: each
    member's `run_groups`, the members in turn."""
    return [
        (policy, name, dataclasses.replace(group, member=k))
        for k, policy in enumerate(members(program))
        for name, group in run_groups(args, policy).items()
    ]


def policy_program(
    args: argparse.Namespace, program: str
) -> tuple[Training, jax.Array, tuple[jax.Array, jax.Array, RunSettings]]:
    """One program (a policy, or a padded program of several): its `Training`, and the PRNG
    keys and (early_stop, normalize_observations, settings) of its runs (`program_groups` in
    order, `--seeds` runs each, the same seeds in every group)."""
    cfg = train_config(args, program)
    groups = [group for _, _, group in program_groups(args, program)]
    training = make_train(cfg)
    settings = stacked_settings(groups, default_run_settings(cfg, training.env), args.seeds)
    early_stop = jnp.repeat(jnp.array([g.early_stop for g in groups]), args.seeds)
    normalize = jnp.repeat(jnp.array([g.normalize_observations for g in groups]), args.seeds)
    keys = jnp.tile(seed_keys(cfg), (len(groups), 1))
    return training, keys, (early_stop, normalize, settings)
