"""Confidence intervals of the omnibus effect sizes: eta-squared and epsilon-squared."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import stats as sps

from spice.report.stats import compare_many, finding
from spice.report.stats_effects import (
    epsilon_squared,
    epsilon_squared_ci,
    eta_squared_ci,
    kruskal_h,
)

INSECT = {
    "A": [10, 7, 20, 14, 14, 12, 10, 23, 17, 20, 14, 13],
    "B": [11, 17, 21, 11, 16, 14, 17, 17, 19, 21, 7, 13],
    "C": [0, 1, 7, 2, 3, 1, 2, 1, 3, 0, 1, 4],
}

small_groups = st.lists(
    st.lists(st.integers(0, 5), min_size=2, max_size=9).map(lambda v: np.array(v, float)),
    min_size=2,
    max_size=4,
)


# scipy warns before it refuses all-equal values; that case is checked here.
@pytest.mark.filterwarnings("ignore:invalid value encountered:RuntimeWarning")
@settings(max_examples=300, deadline=None)
@given(small_groups)
def test_h_is_scipys_kruskal_ties_included(groups: list[np.ndarray]) -> None:
    try:
        expected = float(sps.kruskal(*groups).statistic)
    except ValueError:  # every value the same
        expected = math.nan
    got = float(kruskal_h(groups))
    assert (math.isnan(expected) and math.isnan(got)) or got == pytest.approx(expected, abs=1e-9)


def test_h_of_many_samples_at_once_is_each_samples_h() -> None:
    rng = np.random.default_rng(7)
    groups = [rng.integers(0, 4, size=(6, n)).astype(float) for n in (5, 7, 4)]
    at_once = kruskal_h(groups)
    for i in range(6):
        one = sps.kruskal(*(g[i] for g in groups)).statistic
        assert at_once[i] == pytest.approx(one, abs=1e-9)


def test_the_eta_squared_interval_covers_the_population_value_95_percent_of_the_time() -> None:
    """Three groups of 10 with population eta-squared 0.2, 400 seeded draws."""
    rng = np.random.default_rng(2023)
    f2 = 0.25  # Cohen's f^2; eta^2 = f^2 / (1 + f^2) = 0.2
    means = np.array([-1.0, 0.0, 1.0]) * math.sqrt(f2 * 3 / 2)  # their variance is f^2
    covered = 0
    draws = 400
    for _ in range(draws):
        groups = [rng.normal(m, 1.0, size=10) for m in means]
        f = float(sps.f_oneway(*groups).statistic)
        low, high = eta_squared_ci(f, 2, 27)
        covered += low <= 0.2 <= high
    assert 0.92 <= covered / draws <= 0.98


@pytest.mark.parametrize("f", [0.1, 1.0, 3.0, 4.0, 10.0, 67.42])
def test_the_lower_bound_is_zero_exactly_when_the_test_is_not_significant_at_2_5_percent(
    f: float,
) -> None:
    low, high = eta_squared_ci(f, 2, 27)
    assert 0.0 <= low <= high < 1.0
    assert (low == 0.0) == (sps.f.sf(f, 2, 27) >= 0.025)
    estimate = f * 2 / (f * 2 + 27)
    if low > 0:
        assert low < estimate < high


def test_an_undefined_f_has_no_interval() -> None:
    assert all(math.isnan(b) for b in eta_squared_ci(math.inf, 2, 27))


def test_the_epsilon_squared_interval_is_seeded_and_holds_the_estimate() -> None:
    groups = [np.array(v, float) for v in INSECT.values()]
    n = sum(g.size for g in groups)
    estimate = epsilon_squared(float(sps.kruskal(*groups).statistic), n)
    first, again = epsilon_squared_ci(groups), epsilon_squared_ci(groups)
    assert first == again
    assert 0.0 <= first[0] < estimate < first[1] <= 1.0


def test_findings_and_results_carry_the_intervals() -> None:
    result = compare_many(INSECT)
    low, high = result.epsilon_squared_ci if result.applies == "kruskal" else result.eta_squared_ci
    assert low < high
    text = finding("count", result, list(INSECT))
    assert f"[{low:.2f}, {high:.2f}]" in text
