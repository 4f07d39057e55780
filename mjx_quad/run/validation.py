"""The one validation of a training config: `validate(cfg)` returns it once every check passes
and raises a `ConfigError` of one sentence (the first problem found) otherwise. The command line
(`cli_config.parse_overrides`, a resumed run's config.yaml), the study's configs
(`analysis.study.protocol.train_config`) and the benchmarks' (`training_throughput`,
`reproducibility`) all pass through it, so a value one of them refuses is refused by all, in the
same words. What depends on the algorithm (its hyperparameters' ranges, how its envs, buffer and
chunks must agree, and the other algorithm's settings left alone) is its row of
`learn.algorithms.ALGORITHMS`.
"""

import math

from mjx_quad.errors import ConfigError, exit_bad_input
from mjx_quad.learn.algorithms import ALGORITHMS, algorithm_spec
from mjx_quad.learn.config import NETWORK_PRECISIONS, TrainConfig
from mjx_quad.sim.controllers import planner
from mjx_quad.sim.env import TaskConfig
from mjx_quad.sim.physics_backend import IMPLS
from mjx_quad.sim.policies import PLANNER_POLICIES, POLICIES, STRUCTURED_BOX_NAMES, get_policy


def updates_problem(
    updates_per_step: float,
    num_envs: int,
    names: tuple[str, str] = ("updates_per_step", "num_envs"),
) -> str | None:
    """Why this update-to-data ratio cannot be run, or None. A vectorized step (TD3) or round of
    episodes (one-step DDPG) of `num_envs` envs does `updates_per_step * num_envs` updates, so the
    product must be a whole number of at least 1: anything else would be rounded silently.
    `names` are what the sentence calls the two values (a script's flags, say)."""
    updates = updates_per_step * num_envs
    if math.isfinite(updates) and updates >= 1 - 1e-9 and abs(updates - round(updates)) < 1e-9:
        return None
    return (
        f"{names[0]} x {names[1]} must be a whole number of updates of at least 1 per "
        f"vectorized step (TD3) or round of episodes (DDPG), got {updates_per_step:g} x "
        f"{num_envs} = {updates:g}"
    )


def _padded_problem(policy: str) -> str | None:
    """Why `policy`, names joined by "+", is no padded policy (`policies.padded_policy`), or
    None."""
    try:
        get_policy(policy)
    except ValueError as err:
        return str(err)
    return None


def _run_checks(cfg: TrainConfig) -> list[tuple[bool, str]]:
    """The run's sizes and counts."""
    return [
        (
            cfg.policy in POLICIES or _padded_problem(cfg.policy) is None,
            f"unknown policy {cfg.policy!r}: choose one of {', '.join(POLICIES)}"
            if "+" not in cfg.policy
            else _padded_problem(cfg.policy),
        ),
        (cfg.seeds >= 1, f"seeds must be at least 1, got {cfg.seeds}"),
        (cfg.total_steps > 0, f"total_steps must be positive, got {cfg.total_steps}"),
        (cfg.num_envs >= 1, f"num_envs must be at least 1, got {cfg.num_envs}"),
        (cfg.eval_every > 0, f"eval_every must be positive, got {cfg.eval_every}"),
        (cfg.eval_episodes >= 1, f"eval_episodes must be at least 1, got {cfg.eval_episodes}"),
        (cfg.random_steps >= 0, f"random_steps must be non-negative, got {cfg.random_steps}"),
        (cfg.buffer_size >= 1, f"buffer_size must be at least 1, got {cfg.buffer_size}"),
        (
            (problem := updates_problem(cfg.updates_per_step, cfg.num_envs)) is None,
            problem,
        ),
    ]


def _agent_checks(cfg: TrainConfig) -> list[tuple[bool, str]]:
    """The learning hyperparameters: the policy's algorithm's own, the others' left alone."""
    spec = algorithm_spec(cfg.algorithm)
    others = [
        (
            getattr(cfg, other.config_field) == other.config_type(),
            f"{other.config_field}.* sets the other algorithm: policy={cfg.policy} trains with "
            f"{spec.title}, whose settings are {spec.config_field}.*",
        )
        for other in ALGORITHMS.values()
        if other is not spec
    ]
    return [
        *others,
        *spec.agent_checks(cfg),
        (
            cfg.matmul_precision in NETWORK_PRECISIONS,
            f"matmul_precision must be one of {', '.join(NETWORK_PRECISIONS)}, got "
            f"{cfg.matmul_precision!r}",
        ),
        (
            cfg.buffer_dtype in ("float32", "bfloat16", "float16"),
            f"buffer_dtype must be float32, bfloat16 or float16, got {cfg.buffer_dtype!r}",
        ),
    ]


def _env_checks(cfg: TrainConfig) -> list[tuple[bool, str]]:
    """The task and the physics."""
    return [
        (
            cfg.task.gait in planner.GAIT_NAMES,
            f"task.gait must be one of {', '.join(planner.GAIT_NAMES)}, got {cfg.task.gait!r}",
        ),
        (
            cfg.task.gait == "trot" or cfg.policy in PLANNER_POLICIES,
            "task.gait is the planner's, so only the highly structured and residual policies "
            "take one",
        ),
        (
            cfg.task.residual_bound > 0,
            f"task.residual_bound must be positive (m), got {cfg.task.residual_bound}",
        ),
        (
            cfg.task.residual_bound == TaskConfig.residual_bound or cfg.policy == "residual",
            "task.residual_bound is the residual policy's: pass it with policy=residual",
        ),
        (
            cfg.task.episode_steps >= 1,
            f"task.episode_steps must be at least 1, got {cfg.task.episode_steps}",
        ),
        (
            0 < cfg.task.v_min <= cfg.task.v_max,
            f"need 0 < task.v_min <= task.v_max, got {cfg.task.v_min} and {cfg.task.v_max}",
        ),
        (
            cfg.physics.physics_dt > 0,
            f"physics.physics_dt must be positive, got {cfg.physics.physics_dt}",
        ),
        (
            cfg.physics.substeps >= 1,
            f"physics.substeps must be at least 1, got {cfg.physics.substeps}",
        ),
        (cfg.physics.solver_iterations >= 1, "physics.solver_iterations must be at least 1"),
        (cfg.physics.ls_iterations >= 1, "physics.ls_iterations must be at least 1"),
        (
            cfg.physics.impl in IMPLS,
            f"physics.impl must be one of {', '.join(IMPLS)}, got {cfg.physics.impl!r}",
        ),
        (
            cfg.task.impedance_every_substep
            or cfg.physics.substeps == 1
            or not (cfg.physics.implicit_damping or cfg.physics.mixed_damping),
            "implicit damping with physics.substeps > 1 needs task.impedance_every_substep=true",
        ),
        (
            cfg.task.structured_box in STRUCTURED_BOX_NAMES,
            f"task.structured_box must be one of {', '.join(STRUCTURED_BOX_NAMES)}, got "
            f"{cfg.task.structured_box!r}",
        ),
        (
            cfg.task.structured_box == TaskConfig.structured_box
            or "structured" in cfg.policy.split("+"),
            "task.structured_box is the structured policy's action box: pass it with "
            "policy=structured",
        ),
    ]


def _consistency_checks(cfg: TrainConfig) -> list[tuple[bool, str]]:
    """Fields that must agree with each other, the algorithm's own rules among them."""
    return [
        (
            cfg.total_steps >= cfg.eval_every,
            f"total_steps ({cfg.total_steps}) must be at least eval_every ({cfg.eval_every})",
        ),
        *algorithm_spec(cfg.algorithm).size_checks(cfg),
    ]


def validate(cfg: TrainConfig) -> TrainConfig:
    """`cfg` itself once no value is out of range or inconsistent; else a ConfigError of one
    sentence (the first problem found; a group's checks run only once the groups before it
    passed)."""
    for group in (_run_checks, _agent_checks, _env_checks, _consistency_checks):
        for ok, message in group(cfg):
            if not ok:
                raise ConfigError(message)
    return cfg


def exit_unless_valid(cfg: TrainConfig) -> TrainConfig:
    """`validate`, ending the program with its sentence and exit code 2 (for scripts)."""
    try:
        return validate(cfg)
    except ConfigError as err:
        exit_bad_input(err)
