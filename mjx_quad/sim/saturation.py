"""How saturated an actor's outputs are, read off the action itself: an output whose
pre-activation |u| exceeds 3 sits at its range's end and barely moves under the actor's
gradient. The policies' actions are tanh(u) in [-1, 1] (`action_low` -1) or sigmoid(u) in
[0, 1] (`action_low` 0); the rollouts record both measures at every evaluation.
"""

import jax
import jax.numpy as jnp

# |pre-activation| beyond which an actor output counts as saturated: tanh'(3) < 0.01, so such an
# output barely moves under the actor's gradient and the action sits at its range's end
SATURATION_LEVEL = 3.0


def centred_output(action: jax.Array, action_low: float) -> jax.Array:
    """The action centred to [-1, 1], output by output: a = tanh(u) itself for actions in
    [-1, 1] (`action_low` -1), 2a - 1 = tanh(u / 2) for a = sigmoid(u) in [0, 1] (`action_low`
    0). Near ±1, the output sits at one end of its range."""
    if action_low == -1.0:
        return action
    if action_low == 0.0:
        return 2.0 * action - 1.0
    raise ValueError(f"actions start at -1 (tanh) or 0 (sigmoid), not {action_low}")


def saturated_outputs(action: jax.Array, action_low: float) -> jax.Array:
    """Per output (bool, the action's shape): its pre-activation |u| > 3, read off the action
    itself through `centred_output` (tanh(u), or tanh(u / 2) for a sigmoid)."""
    centred = centred_output(action, action_low)
    level = SATURATION_LEVEL if action_low == -1.0 else SATURATION_LEVEL / 2
    return jnp.abs(centred) > jnp.tanh(level)


def saturated_fraction(action: jax.Array, action_low: float) -> jax.Array:
    """Fraction of each action's outputs (last axis) whose pre-activation |u| > 3
    (`saturated_outputs`)."""
    return jnp.mean(saturated_outputs(action, action_low), axis=-1)
