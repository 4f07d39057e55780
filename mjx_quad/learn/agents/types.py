"""The items the replay buffers store."""

import jax
from flax import struct


@struct.dataclass
class Transition:
    """One environment step for TD3 (leading batch axes allowed on every field)."""

    obs: jax.Array
    """observation before the step, (obs_size,)"""
    action: jax.Array
    """action taken, (action_size,) in [-1, 1]"""
    reward: jax.Array
    """reward of the step, ()"""
    next_obs: jax.Array
    """observation after the step (before any auto-reset), (obs_size,)"""
    terminated: jax.Array
    """1.0 for a true termination, 0.0 when running or truncated by the time limit, ()"""


@struct.dataclass
class EpisodeTuple:
    """One finished episode for one-step DDPG: (v_d, a, R)."""

    v_d: jax.Array
    """desired velocity of the episode, (1,)"""
    action: jax.Array
    """the episode's constant action, (action_size,) in [0, 1]"""
    episode_return: jax.Array
    """sum of the episode's rewards, ()"""
