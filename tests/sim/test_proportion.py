"""The Wilson interval of a success rate, against scipy's (``binomtest(...).proportion_ci``)."""

from __future__ import annotations

import pytest
from scipy.stats import binomtest

from gaitlib.errors import ConfigError
from gaitlib.sim.proportion import wilson_interval


@pytest.mark.parametrize(
    ("k", "n"), [(0, 1), (1, 1), (0, 5), (5, 5), (3, 5), (19, 20), (20, 20), (7, 10), (1, 40)]
)
def test_wilson_interval_agrees_with_scipy(k, n):
    reference = binomtest(k, n).proportion_ci(confidence_level=0.95, method="wilson")
    low, high = wilson_interval(k, n)
    assert low == pytest.approx(reference.low, abs=1e-12)
    assert high == pytest.approx(reference.high, abs=1e-12)


def test_wilson_interval_matches_a_hand_computed_value():
    """19 of 20 (Wilson 1927's formula by hand, z = 1.96): [0.7639, 0.9911]."""
    low, high = wilson_interval(19, 20)
    assert (round(low, 4), round(high, 4)) == (0.7639, 0.9911)


def test_all_successes_reach_one_and_none_reach_zero():
    assert wilson_interval(20, 20)[1] == 1.0 and wilson_interval(0, 20)[0] == 0.0
    assert 0.8 < wilson_interval(20, 20)[0] < 0.85  # 20 of 20 is not proof of 100 %


@pytest.mark.parametrize(("k", "n"), [(1, 0), (-1, 5), (6, 5), (True, 5)])
def test_impossible_counts_are_refused(k, n):
    with pytest.raises(ConfigError):
        wilson_interval(k, n)
