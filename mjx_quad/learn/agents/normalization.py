"""Running mean and standard deviation of observations (brax's `normalize_observations`).

TD3's networks see (obs - mean) / std, with the statistics of every observation seen so far;
the replay buffer keeps the raw observations, so each update normalizes its batch with the
current statistics. Statistics that have seen nothing (count 0) are the identity, exactly
((x - 0) / 1 = x): a run that never updates them trains on raw observations.
"""

import jax
import jax.numpy as jnp
from flax import struct

STD_FLOOR = 1e-2  # a feature that has not varied yet is not blown up by a vanishing std


@struct.dataclass
class ObservationStatistics:
    """Count, mean and summed squared deviations (Welford) of the observations seen."""

    count: jax.Array  # float32: observations seen
    mean: jax.Array  # (obs_size,)
    summed_variance: jax.Array  # (obs_size,) sum of squared deviations from the mean


def init(size: int) -> ObservationStatistics:
    """Statistics of no observation: the identity."""
    return ObservationStatistics(jnp.zeros(()), jnp.zeros(size), jnp.zeros(size))


def update(
    stats: ObservationStatistics, batch: jax.Array, weight: jax.Array
) -> ObservationStatistics:
    """Merge a batch (n, obs_size) of observations, each counted `weight` (n,) times (0 or 1;
    all 0 leaves the statistics as they are), by Chan et al.'s parallel update."""
    n = jnp.sum(weight)
    batch_mean = jnp.sum(weight[:, None] * batch, axis=0) / jnp.maximum(n, 1.0)
    batch_variance = jnp.sum(weight[:, None] * (batch - batch_mean) ** 2, axis=0)
    count = stats.count + n
    delta = batch_mean - stats.mean
    share = n / jnp.maximum(count, 1.0)
    return ObservationStatistics(
        count=count,
        mean=stats.mean + delta * share,
        summed_variance=stats.summed_variance + batch_variance + delta**2 * stats.count * share,
    )


def mean_and_std(stats: ObservationStatistics) -> tuple[jax.Array, jax.Array]:
    """The mean and the floored std to normalize with; (0, 1) before any observation."""
    seen = stats.count > 0
    std = jnp.sqrt(stats.summed_variance / jnp.maximum(stats.count, 1.0))
    return jnp.where(seen, stats.mean, 0.0), jnp.where(seen, jnp.maximum(std, STD_FLOOR), 1.0)


def normalize(x: jax.Array, stats: ObservationStatistics) -> jax.Array:
    """Observations (..., obs_size) in the statistics' units."""
    mean, std = mean_and_std(stats)
    return (x - mean) / std
