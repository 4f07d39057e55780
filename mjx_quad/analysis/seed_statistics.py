"""Statistics over seeds: the interquartile mean and percentile-bootstrap confidence intervals
(the rliable method: Agarwal et al. 2021, with one task per policy, so the stratified bootstrap is
the plain one over seeds), built on scipy's `bootstrap`.

A seed that never reaches 700 has no rise step; `rise_steps_for_statistics` counts it at the
run's budget (a lower bound on its true rise), so intervals of rise steps are conservative for
the policy that has such seeds, and `share_not_reached` says how many there were.
"""

from collections.abc import Callable, Sequence

import numpy as np
from scipy import stats

CONFIDENCE = 0.95
RESAMPLES = 10_000


def iqm(values, axis=None):
    """The interquartile mean: the mean of the middle half (25 % trimmed from each end), over
    `axis` (all values by default)."""
    return stats.trim_mean(np.asarray(values, float), 0.25, axis=axis)


def interval(
    values: Sequence[float], statistic: Callable = iqm, seed: int = 0
) -> tuple[float, float, float]:
    """(statistic, low, high): the statistic of the seeds and its 95 % percentile-bootstrap
    interval; `statistic(values, axis=...)` as numpy's reductions take it. A sample of one value,
    or of equal values, gives a zero-width interval."""
    x = np.asarray(values, float)
    point = float(statistic(x))
    if x.size < 2 or np.all(x == x[0]):
        return point, point, point
    return (point, *_bootstrap((x,), lambda s, axis=-1: statistic(s, axis=axis), seed))


def ratio_interval(
    a: Sequence[float], b: Sequence[float], statistic: Callable = iqm, seed: int = 0
) -> tuple[float, float, float]:
    """statistic(a) / statistic(b) and its 95 % interval, the two groups of seeds resampled
    independently ("needs about 1/3 of the steps": a ratio near 1/3 whose interval holds it)."""
    a, b = np.asarray(a, float), np.asarray(b, float)

    def ratio(x, y, axis=-1):
        return statistic(x, axis=axis) / statistic(y, axis=axis)

    return (float(statistic(a) / statistic(b)), *_bootstrap((a, b), ratio, seed))


def _bootstrap(samples: tuple, statistic: Callable, seed: int) -> tuple[float, float]:
    """The 95 % percentile-bootstrap interval (low, high) of `statistic` over `samples`."""
    result = stats.bootstrap(
        samples,
        statistic,
        confidence_level=CONFIDENCE,
        n_resamples=RESAMPLES,
        method="percentile",
        rng=np.random.default_rng(seed),
    )
    return float(result.confidence_interval.low), float(result.confidence_interval.high)


def rise_steps_for_statistics(rise_steps: Sequence[int | None], budget: int) -> np.ndarray:
    """Each seed's rise step, a seed that never rose counted at `budget` (a lower bound)."""
    return np.array([budget if r is None else r for r in rise_steps], float)


def share_not_reached(rise_steps: Sequence[int | None]) -> float:
    """The share of seeds whose curve never reached the rise level."""
    return float(np.mean([r is None for r in rise_steps]))


def performance_profile(values: Sequence[float], thresholds: Sequence[float]) -> np.ndarray:
    """For each threshold, the share of seeds whose value exceeds it (rliable's profile)."""
    x = np.asarray(values, float)
    return np.array([np.mean(x > t) for t in thresholds])


def share_interval(hits: Sequence[bool]) -> tuple[float, float, float]:
    """The share of seeds with a hit, and its 95 % percentile-bootstrap interval."""
    return interval(np.asarray(hits, float), np.mean)


def performance_profile_band(values: Sequence[float], thresholds: Sequence[float]) -> np.ndarray:
    """(3, len(thresholds)): `performance_profile` and its 95 % bootstrap band (rows: share, low,
    high)."""
    x = np.asarray(values, float)
    return np.array([share_interval(x > t) for t in thresholds]).T
