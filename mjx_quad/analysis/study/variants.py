"""The settings `--variants` may change, one early-stop group of runs each in a policy's program:
what each concerns, how its value is read, and how a run's traced settings take it."""

import dataclasses
from collections.abc import Callable
from typing import Any

import jax.numpy as jnp

from mjx_quad.learn.loops.common import RunSettings
from mjx_quad.sim.policies import POLICIES, structured_box_index


def _box_name(value: str) -> str:
    structured_box_index(value)  # raises on an unknown box
    return value


@dataclasses.dataclass(frozen=True)
class VariantSetting:
    """One setting --variants may change: the policies it concerns, how its value is read, and
    how a run's traced settings take it."""

    policies: tuple[str, ...]
    parse: Callable[[str], Any]  # raises KeyError or ValueError on a bad value
    apply: Callable[[RunSettings, Any], RunSettings]


def _set_task(name: str, make: Callable) -> Callable[[RunSettings, Any], RunSettings]:
    """An `apply` that sets the task settings' field `name` to `make(value)`."""
    return lambda s, v: s.replace(task=s.task.replace(**{name: make(v)}))


VARIANT_SETTINGS = {
    "box": VariantSetting(
        ("structured",),
        _box_name,
        _set_task("structured_box", lambda v: jnp.int32(structured_box_index(v))),
    ),
    "noise": VariantSetting(
        ("direct", "structured"),
        float,
        lambda s, v: s.replace(exploration_noise=jnp.float32(v)),
    ),
    "damping": VariantSetting(
        tuple(POLICIES),
        lambda v: {"explicit": False, "implicit": True}[v],
        _set_task("implicit_damping", jnp.asarray),
    ),
    "energy": VariantSetting(tuple(POLICIES), float, _set_task("energy_weight", jnp.float32)),
}


def parse_variants(text: str) -> list[tuple[str, str]]:
    """--variants as (setting, value) pairs, each checked; a bad item raises one sentence."""
    variants = []
    for item in filter(None, text.split(",")):
        setting, _, value = item.partition("=")
        if setting not in VARIANT_SETTINGS or not value:
            raise ValueError(
                f"--variants item {item!r} is not setting=value with a setting of "
                f"{', '.join(VARIANT_SETTINGS)}"
            )
        try:
            VARIANT_SETTINGS[setting].parse(value)
        except (KeyError, ValueError):
            message = f"--variants item {item!r} has a value {setting} cannot take"
            raise ValueError(message) from None
        variants.append((setting, value))
    return variants
