"""Command-line overrides -> a validated `TrainConfig`, through hydra's compose API.

Every mistake ends in one `ConfigError` sentence: unknown keys (with the nearest valid key),
values of the wrong type, and values out of range (`validation.validate`, which the study and the
benchmarks' configs pass through too).
"""

import dataclasses
import difflib
import inspect
import re
import typing

from hydra import compose, initialize
from hydra.core.config_store import ConfigStore
from hydra.errors import ConfigCompositionException
from omegaconf import OmegaConf

from mjx_quad.errors import ConfigError
from mjx_quad.learn.config import TrainConfig
from mjx_quad.run.validation import validate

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
    if "+" in cfg.policy:
        raise ConfigError(
            f"policy={cfg.policy} pads several policies into one program, which only the study "
            "runs (benchmarks/rise_steps.py): the command line trains one policy"
        )
    return validate(cfg)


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
