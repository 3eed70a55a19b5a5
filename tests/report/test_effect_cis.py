"""Confidence intervals of the omnibus effect sizes: eta-squared and epsilon-squared."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import stats as sps

from spice.report.stats import compare_many, compare_two, finding
from spice.report.stats_effects import (
    Z975,
    auc_ci,
    epsilon_squared,
    epsilon_squared_ci,
    eta_squared_ci,
    kruskal_h,
    rank_biserial,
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


@pytest.mark.parametrize("n", [3, 5, 10])
def test_a_fully_separated_sample_has_an_interval_that_reaches_the_boundary_only_at_one_end(
    n: int,
) -> None:
    fast = [float(v) for v in range(n)]
    slow = [float(v) for v in range(100, 100 + n)]
    up = compare_two(slow, fast).rank_biserial
    down = compare_two(fast, slow).rank_biserial
    assert up.value == 1.0 and up.high == 1.0
    assert -1.0 < up.low < 1.0  # not [1.00, 1.00]
    assert f"{up.low:.2f}" != "1.00"
    assert (down.value, down.low, down.high) == pytest.approx((-1.0, -1.0, -up.low))
    # The lower bound is the theta whose own variance puts theta-hat = 1 at z SEs.
    theta = (up.low + 1) / 2
    n_star = n - 1.0
    var = theta * (1 - theta) * (1 + (n_star - 1) * ((1 - theta) / (2 - theta)
                                                      + theta / (1 + theta))) / (n * n)  # fmt: skip
    assert (1 - theta) ** 2 == pytest.approx(Z975**2 * var, rel=1e-9)


def test_more_runs_narrow_the_separated_interval() -> None:
    lows = [rank_biserial(n * n, n, n).low for n in (3, 5, 10, 30)]
    assert lows == sorted(lows) and lows[-1] < 1.0


def test_the_interval_holds_the_estimate_and_is_symmetric_under_swapping() -> None:
    for u, n1, n2 in [(0, 4, 6), (3, 4, 6), (12, 4, 6), (24, 4, 6), (12.5, 5, 5)]:
        r = rank_biserial(u, n1, n2)
        assert -1.0 <= r.low <= r.value <= r.high <= 1.0
        assert r.low < r.high
        swapped = rank_biserial(n1 * n2 - u, n2, n1)
        assert (swapped.value, swapped.low, swapped.high) == pytest.approx(
            (-r.value, -r.high, -r.low), abs=1e-9
        )


def test_the_auc_interval_covers_the_population_value_about_95_percent_of_the_time() -> None:
    """Two normal samples of 8 a shift of 1.5 SD apart (theta = 0.856), 600 seeded draws."""
    rng = np.random.default_rng(2006)
    theta = float(sps.norm.cdf(1.5 / math.sqrt(2)))
    draws, covered = 600, 0
    for _ in range(draws):
        x, y = rng.normal(1.5, 1.0, 8), rng.normal(0.0, 1.0, 8)
        u = float(sps.mannwhitneyu(x, y).statistic)
        low, high = auc_ci(u / 64, 8, 8)
        covered += low <= theta <= high
    assert 0.91 <= covered / draws <= 0.99
