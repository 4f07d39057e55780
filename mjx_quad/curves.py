"""Summaries of learning curves: rise step and highest reward (the paper's Table II rows)."""

import numpy as np

RISE_LEVEL = 700.0  # 70 % of the maximum return of 1000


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
