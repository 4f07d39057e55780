"""Summaries of learning curves: rise step and highest reward (the paper's Table II rows), and
how many seeds ended with a saturated actor."""

import numpy as np

RISE_LEVEL = 700.0  # 70 % of the maximum return of 1000
# a seed is "saturated" (its actor's gradient has died) when at least this share of its actor's
# outputs have |pre-activation| > 3 at its last evaluation
SATURATED_SHARE = 0.9


def rise_step(steps: np.ndarray, returns: np.ndarray, level: float = RISE_LEVEL) -> int | None:
    """First evaluation step where the mean over seeds reaches `level`; None if it never does.

    `returns` is (seeds, n) or (n,); NaN (not yet evaluated) points are ignored.
    """
    mean = np.nanmean(np.atleast_2d(returns), axis=0)
    hits = np.nonzero(np.nan_to_num(mean, nan=-np.inf) >= level)[0]
    return int(steps[hits[0]]) if hits.size else None


def highest_reward(returns: np.ndarray) -> float:
    """Maximum of the seed-mean curve."""
    return float(np.nanmax(np.nanmean(np.atleast_2d(returns), axis=0)))


def saturated_seeds(saturation: list, share: float = SATURATED_SHARE) -> int:
    """Seeds whose last recorded saturation (per seed lists; None for no point) is >= `share`."""
    return sum(1 for s in saturation if s and s[-1] is not None and s[-1] >= share)
