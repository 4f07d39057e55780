"""The task's reward as named terms, and its fall condition (docs/MODEL.md §6): one definition
for the MJX env (jnp, traced, vmapped) and the Gymnasium env (NumPy floats on native MuJoCo).

Only arithmetic that both array kinds share is used here, so each env gets its own kind back.
"""

import functools
import operator
from typing import Any

TERMS = ("velocity", "energy")  # the names every env logs, as reward_<name>


def terms(forward_velocity: Any, v_d: Any, mean_power: Any, energy_weight: Any) -> dict[str, Any]:
    """The paper's velocity term 1 − |v − v_d| / v_d and the authors' energy term
    −energy_weight · mean Σ|τ q̇| (0 by default), each with its weight applied."""
    return {
        "velocity": 1.0 - abs(forward_velocity - v_d) / v_d,
        "energy": -energy_weight * mean_power,
    }


def total(named: dict[str, Any]) -> Any:
    """The reward: the sum of its terms."""
    return functools.reduce(operator.add, (named[name] for name in TERMS))


def fallen(pitch: Any, height: Any, max_pitch: float, min_height: float) -> Any:
    """|pitch| beyond max_pitch or the torso below min_height (a fall; early stop ends on it)."""
    return (abs(pitch) > max_pitch) | (height < min_height)
