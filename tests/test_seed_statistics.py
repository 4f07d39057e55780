"""Seed statistics on synthetic data with known answers."""

import numpy as np
import pytest

from mjx_quad.analysis import seed_statistics as st


def test_the_interquartile_mean_is_the_mean_of_the_middle_half():
    assert st.iqm([1, 2, 3, 4, 5, 6, 7, 8]) == 4.5  # mean of 3, 4, 5, 6
    assert st.iqm([0, 10, 10, 10, 10, 10, 10, 1000]) == 10.0  # both outliers trimmed


def test_a_bootstrap_interval_covers_the_true_mean_with_the_normal_width():
    x = np.random.default_rng(1).normal(5.0, 2.0, 400)
    point, low, high = st.interval(x, np.mean)
    assert low < 5.0 < high and low < point < high
    expected = 2 * 1.96 * 2.0 / np.sqrt(400)  # the normal approximation's width
    assert high - low == pytest.approx(expected, rel=0.15)


def test_equal_values_give_a_zero_width_interval():
    assert st.interval([700.0] * 5) == (700.0, 700.0, 700.0)


def test_a_ratio_interval_holds_the_true_ratio_and_excludes_one():
    rng = np.random.default_rng(2)
    fast, slow = rng.normal(1e5, 1e4, 64), rng.normal(3e5, 3e4, 64)
    point, low, high = st.ratio_interval(fast, slow)
    assert low < 1 / 3 < high and high < 1.0
    assert point == pytest.approx(1 / 3, rel=0.05)


def test_seeds_that_never_rose_count_at_the_budget_and_are_counted():
    rises = [5e4, None, 1e5, None]
    np.testing.assert_array_equal(
        st.rise_steps_for_statistics(rises, 300_000), [5e4, 3e5, 1e5, 3e5]
    )
    assert st.share_not_reached(rises) == 0.5


def test_a_performance_profile_is_the_share_above_each_threshold():
    profile = st.performance_profile([100, 500, 700, 800], [0, 600, 750, 900])
    np.testing.assert_array_equal(profile, [1.0, 0.5, 0.25, 0.0])


def test_a_profile_band_holds_the_profile_and_is_zero_wide_where_all_seeds_agree():
    values, thresholds = [100, 500, 700, 800], [0, 600, 750, 900]
    share, low, high = st.performance_profile_band(values, thresholds)
    np.testing.assert_array_equal(share, st.performance_profile(values, thresholds))
    assert np.all(low <= share) and np.all(share <= high)
    assert (low[0], high[0]) == (1.0, 1.0) and (low[-1], high[-1]) == (0.0, 0.0)
    assert low[1] < 0.5 < high[1]
