"""Command-line overrides -> a validated `TrainConfig`, through hydra's compose API.

Every mistake ends in one `ConfigError` sentence: unknown keys (with the nearest valid key),
values of the wrong type, and values out of range.
"""

import dataclasses
import difflib
import inspect
import math
import re
import typing

from hydra import compose, initialize
from hydra.core.config_store import ConfigStore
from hydra.errors import ConfigCompositionException
from omegaconf import OmegaConf

from mjx_quad.errors import ConfigError
from mjx_quad.learn.config import NETWORK_PRECISIONS, TrainConfig
from mjx_quad.sim.controllers import planner
from mjx_quad.sim.env import TaskConfig
from mjx_quad.sim.physics_backend import IMPLS
from mjx_quad.sim.policies import POLICIES, STRUCTURED_BOX_NAMES

_SCHEMA_NAME = "mjx_quad_train"


def _fields(cls, prefix: str = "") -> dict[str, type]:
    """Dotted key -> annotated type for every leaf field of a config dataclass."""
    hints = typing.get_type_hints(cls)
    out = {}
    for field in dataclasses.fields(cls):
        kind = hints[field.name]
        if dataclasses.is_dataclass(kind):
            out.update(_fields(kind, f"{prefix}{field.name}."))
        else:
            out[prefix + field.name] = kind
    return out


FIELDS = _fields(TrainConfig)
INT32_LIMIT = 2**31 - 1  # counters and sizes are int32 arrays


def _field_comments(cls) -> dict[str, str]:
    """Field name -> its one-line doc: the comment after the field, or the comment lines just
    above it (how config.py, env.py and robot.py document their fields)."""
    lines = inspect.getsource(cls).splitlines()
    docs = {}
    for i, line in enumerate(lines):
        match = re.match(r"\s+(\w+): [^#]*?(?:\s#\s?(.*))?$", line)
        if not match or match.group(1) not in {f.name for f in dataclasses.fields(cls)}:
            continue
        comment, above = match.group(2), []
        while not comment and i > 0 and lines[i - 1].strip().startswith("#"):
            i -= 1
            above.insert(0, lines[i].strip().lstrip("#").strip())
        docs[match.group(1)] = comment or " ".join(above)
    return docs


def field_help(cls=TrainConfig, prefix: str = "") -> list[tuple[str, str, str]]:
    """(dotted key, default, one-line doc) of every leaf field, in declaration order."""
    hints, docs, rows = typing.get_type_hints(cls), _field_comments(cls), []
    default = cls()
    for field in dataclasses.fields(cls):
        value = getattr(default, field.name)
        if dataclasses.is_dataclass(hints[field.name]):
            rows += field_help(hints[field.name], f"{prefix}{field.name}.")
        else:
            rows.append((prefix + field.name, _as_override(value), docs.get(field.name, "")))
    return rows


def _as_override(value) -> str:
    """A default as it would be written in a key=value override."""
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, tuple):
        return "[" + ",".join(map(str, value)) + "]"
    return str(value) if value != "" else "''"


def help_text() -> str:
    """What `python -m mjx_quad.train --help` prints: usage and every field with its default."""
    rows = field_help()
    width = max(len(f"{key}={default}") for key, default, _ in rows)
    lines = [
        "usage: python -m mjx_quad.train [key=value ...]",
        "       python -m mjx_quad.train resume=runs/<folder> [progress=false]",
        "",
        "Train one policy's runs (seeds) in one vmapped program and write a run folder.",
        "Every key, its default and what it sets:",
        "",
    ]
    lines += [f"  {f'{key}={default}':<{width}}  {doc}".rstrip() for key, default, doc in rows]
    return "\n".join(lines)


def _register_schema() -> None:
    node = OmegaConf.structured(TrainConfig)
    OmegaConf.set_readonly(node, False)
    for key in FIELDS:  # frozen dataclasses and tuples come in read-only: open every level
        parent, _, leaf = key.rpartition(".")
        container = OmegaConf.select(node, parent) if parent else node
        OmegaConf.set_readonly(container, False)
        OmegaConf.set_readonly(container._get_node(leaf), False)
    ConfigStore.instance().store(name=_SCHEMA_NAME, node=node)


def _normalize(override: str) -> str:
    """Check the key exists and let integer fields accept '3e5'-style values."""
    key, sep, value = override.partition("=")
    key = key.strip()
    if not sep:
        raise ConfigError(f"override {override!r} is not of the form key=value")
    if key not in FIELDS:
        near = difflib.get_close_matches(key, FIELDS, n=1, cutoff=0.5)
        hint = f"; did you mean {near[0]!r}?" if near else f"; valid keys: {', '.join(FIELDS)}"
        raise ConfigError(f"unknown config key {key!r}{hint}")
    if FIELDS[key] is int:
        try:
            number = float(value)
        except ValueError:
            raise ConfigError(f"{key} must be an integer, got {value!r}") from None
        if not number.is_integer():
            raise ConfigError(f"{key} must be an integer, got {value!r}")
        if abs(number) > INT32_LIMIT:
            raise ConfigError(f"{key} must be below 2**31 (an int32 counter), got {value}")
        value = str(int(number))
    return f"{key}={value}"


def _build(cls, values: dict):
    """Instantiate a (frozen) config dataclass from plain values, lists becoming tuples."""
    hints = typing.get_type_hints(cls)
    kwargs = {}
    for field in dataclasses.fields(cls):
        value, kind = values[field.name], hints[field.name]
        if dataclasses.is_dataclass(kind):
            value = _build(kind, value)
        elif isinstance(value, list):
            value = tuple(value)
        kwargs[field.name] = value
    return cls(**kwargs)


def parse_overrides(overrides: list[str]) -> TrainConfig:
    """Compose the config from `key=value` overrides and validate it."""
    if _SCHEMA_NAME not in ConfigStore.instance().repo:
        _register_schema()
    normalized = [_normalize(o) for o in overrides]
    try:
        with initialize(version_base=None, config_path=None):
            composed = compose(config_name=_SCHEMA_NAME, overrides=normalized)
    except ConfigCompositionException as err:
        cause = err.__cause__ or err
        detail = str(cause).strip().splitlines()[0]
        raise ConfigError(f"{err}: {detail}") from None
    cfg = _build(TrainConfig, OmegaConf.to_container(composed, resolve=True))
    validate(cfg)
    return cfg


def to_yaml(cfg: TrainConfig) -> str:
    """The resolved config as YAML (what a run folder's config.yaml holds)."""
    return OmegaConf.to_yaml(OmegaConf.structured(cfg))


def from_yaml(text: str) -> TrainConfig:
    """A config read back from a run folder's config.yaml."""
    values = OmegaConf.to_container(OmegaConf.create(text), resolve=True)
    try:
        return _build(TrainConfig, values)
    except (KeyError, TypeError) as err:
        raise ConfigError(f"config.yaml does not match this version of mjx_quad: {err}") from None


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


def _run_checks(cfg: TrainConfig) -> list[tuple[bool, str]]:
    """The run's sizes and counts."""
    return [
        (
            cfg.policy in POLICIES,
            f"unknown policy {cfg.policy!r}: choose one of {', '.join(POLICIES)}",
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
    """The learning hyperparameters: the policy's algorithm's own, the other's left alone."""
    if cfg.algorithm == "td3":
        a, name, other, other_name = cfg.td3, "td3", cfg.ddpg, "ddpg"
    else:
        a, name, other, other_name = cfg.ddpg, "ddpg", cfg.td3, "td3"
    checks = [
        (
            other == type(other)(),
            f"{other_name}.* sets the other algorithm: policy={cfg.policy} trains with "
            f"{'TD3' if name == 'td3' else 'one-step DDPG'}, whose settings are {name}.*",
        ),
        (a.learning_rate > 0, f"{name}.learning_rate must be positive, got {a.learning_rate}"),
        (a.batch_size >= 1, f"{name}.batch_size must be at least 1, got {a.batch_size}"),
        (a.exploration_noise >= 0, f"{name}.exploration_noise must be non-negative"),
        (
            all(h >= 1 for h in getattr(a, "actor_hidden", ()) + a.critic_hidden),
            "hidden layer sizes must be positive",
        ),
    ]
    if name == "td3":
        checks += [
            (a.policy_delay >= 1, f"td3.policy_delay must be at least 1, got {a.policy_delay}"),
            (0 <= a.discount <= 1, f"td3.discount must be in [0, 1], got {a.discount}"),
            (a.num_critics >= 1, f"td3.num_critics must be at least 1, got {a.num_critics}"),
        ]
    else:
        checks.append(
            (a.num_updates >= 1, f"ddpg.num_updates must be at least 1, got {a.num_updates}")
        )
    return checks + [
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
            cfg.task.gait == "trot" or cfg.policy == "highly_structured",
            "task.gait is the planner's, so only the highly structured policy takes one",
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
            cfg.task.structured_box == TaskConfig.structured_box or cfg.policy == "structured",
            "task.structured_box is the structured policy's action box: pass it with "
            "policy=structured",
        ),
    ]


def _consistency_checks(cfg: TrainConfig) -> list[tuple[bool, str]]:
    """Fields that must agree with each other."""
    return [
        (
            cfg.total_steps >= cfg.eval_every,
            f"total_steps ({cfg.total_steps}) must be at least eval_every ({cfg.eval_every})",
        ),
        (
            cfg.algorithm != "td3" or cfg.eval_every % cfg.num_envs == 0,
            f"eval_every ({cfg.eval_every}) must be a multiple of num_envs ({cfg.num_envs})",
        ),
        (
            cfg.algorithm == "td3" or cfg.num_envs <= cfg.buffer_episodes,
            f"num_envs ({cfg.num_envs}) must not exceed the episodes the buffer holds "
            f"(buffer_size / task.episode_steps = {cfg.buffer_episodes})",
        ),
        (
            cfg.algorithm != "td3" or cfg.buffer_size >= cfg.td3.batch_size,
            "buffer_size must be at least td3.batch_size",
        ),
        (
            cfg.algorithm != "td3"
            or (cfg.buffer_size % cfg.num_envs == 0 and cfg.buffer_size >= 2 * cfg.num_envs),
            f"buffer_size ({cfg.buffer_size}) must be a multiple of num_envs ({cfg.num_envs}), "
            "at least twice it",
        ),
    ]


def validate(cfg: TrainConfig) -> None:
    """Reject values that are out of range or inconsistent, one sentence each (the first
    problem found; a group's checks run only once the groups before it passed)."""
    for group in (_run_checks, _agent_checks, _env_checks, _consistency_checks):
        for ok, message in group(cfg):
            if not ok:
                raise ConfigError(message)
