"""Correctness of spice.report.stats against R's documented outputs, plus properties.

Reference numbers are R's printed results for its own datasets (sleep,
InsectSprays, ToothGrowth), copied as numbers; each is asserted to the printed
precision.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import stats as sps

from spice.report.stats import (
    assumptions,
    boxplot_stats,
    compare_many,
    compare_two,
    finding,
    fivenum,
    holm,
    trend,
)

SLEEP_1 = [0.7, -1.6, -0.2, -1.2, -0.1, 3.4, 3.7, 0.8, 0.0, 2.0]
SLEEP_2 = [1.9, 0.8, 1.1, 0.1, -0.1, 4.4, 5.5, 1.6, 4.6, 3.4]
INSECT = {
    "A": [10, 7, 20, 14, 14, 12, 10, 23, 17, 20, 14, 13],
    "B": [11, 17, 21, 11, 16, 14, 17, 17, 19, 21, 7, 13],
    "C": [0, 1, 7, 2, 3, 1, 2, 1, 3, 0, 1, 4],
    "D": [3, 5, 12, 6, 4, 3, 5, 5, 5, 5, 2, 4],
    "E": [3, 5, 3, 5, 3, 6, 1, 1, 3, 2, 6, 4],
    "F": [11, 9, 15, 22, 15, 16, 13, 10, 26, 26, 24, 13],
}
# R datasets::ToothGrowth$len, in row order.
TOOTH_LEN = [
    4.2, 11.5, 7.3, 5.8, 6.4, 10, 11.2, 11.2, 5.2, 7, 16.5, 16.5, 15.2, 17.3, 22.5,
    17.3, 13.6, 14.5, 18.8, 15.5, 23.6, 18.5, 33.9, 25.5, 26.4, 32.5, 26.7, 21.5, 23.3, 29.5,
    15.2, 21.5, 17.6, 9.7, 14.5, 10, 8.2, 9.4, 16.5, 9.7, 19.7, 23.3, 23.6, 26.4, 20,
    25.2, 25.8, 21.2, 14.5, 27.3, 25.5, 26.4, 22.4, 24.5, 24.8, 30.9, 26.4, 27.3, 29.4, 23,
]  # fmt: skip


def test_t_test_matches_r_sleep() -> None:
    # R: t.test(extra ~ group, data = sleep, var.equal = TRUE)
    # t = -1.8608, df = 18, p-value = 0.07919
    r = compare_two(SLEEP_1, SLEEP_2)
    assert r.t == pytest.approx(-1.8608, abs=5e-5)
    assert r.df == 18
    assert r.t_p == pytest.approx(0.07919, abs=5e-6)


def test_wilcox_matches_r_sleep_with_ties() -> None:
    # R: wilcox.test(extra ~ group, data = sleep)  (correct = TRUE, ties -> normal approx.)
    # W = 25.5, p-value = 0.06933
    r = compare_two(SLEEP_1, SLEEP_2)
    assert r.u == 25.5
    assert r.u_method == "asymptotic"
    assert r.u_p == pytest.approx(0.06933, abs=5e-6)


def test_wilcox_exact_without_ties_as_r() -> None:
    # R uses the exact distribution for n < 50 without ties; W = 0 for fully
    # separated samples of 3 and 3 gives exact p = 2/20 = 0.1.
    r = compare_two([1.0, 2.0, 3.0], [4.0, 5.0, 6.0])
    assert r.u_method == "exact"
    assert r.u == 0
    assert r.u_p == pytest.approx(0.1)


def test_shapiro_matches_r_toothgrowth() -> None:
    # R: shapiro.test(ToothGrowth$len)  W = 0.96743, p-value = 0.1091
    assert sps.shapiro(TOOTH_LEN).statistic == pytest.approx(0.96743, abs=5e-6)
    a = assumptions({"len": TOOTH_LEN})
    assert a.shapiro["len"] == pytest.approx(0.1091, abs=5e-5)
    assert a.normal


def test_bartlett_matches_r_insectsprays() -> None:
    # R: bartlett.test(InsectSprays$count, InsectSprays$spray)
    # Bartlett's K-squared = 25.96, df = 5, p-value = 9.085e-05
    a = assumptions(INSECT)
    assert sps.bartlett(
        *(np.asarray(v, float) for v in INSECT.values())
    ).statistic == pytest.approx(25.96, abs=5e-3)
    assert a.bartlett == pytest.approx(9.085e-05, abs=5e-9)
    assert not a.homogeneous


def test_kruskal_and_aov_match_r_insectsprays() -> None:
    # R: kruskal.test(count ~ spray, data = InsectSprays)
    # Kruskal-Wallis chi-squared = 54.691, df = 5, p-value = 1.511e-10
    # R: summary(aov(count ~ spray, data = InsectSprays))  F value 34.7, Pr(>F) < 2e-16
    o = compare_many(INSECT)
    assert o.h == pytest.approx(54.691, abs=5e-4)
    assert o.h_df == 5
    assert o.h_p == pytest.approx(1.511e-10, abs=5e-14)
    assert o.f == pytest.approx(34.70, abs=5e-3)
    assert o.f_df == (5, 66)
    assert o.f_p < 2e-16
    # Bartlett fails, so Kruskal-Wallis applies and ANOVA is marked as in table A.4.
    assert o.applies == "kruskal"
    assert o.marks == {"anova": "*", "kruskal": ""}
    assert o.posthoc and all(h.method == "dunn-holm" for h in o.posthoc)


def test_fivenum_matches_r() -> None:
    # R: fivenum(1:10) -> 1.0 3.0 5.5 8.0 10.0 ; fivenum(1:11) -> 1.0 3.5 6.0 8.5 11.0
    assert fivenum(np.arange(1, 11)) == (1.0, 3.0, 5.5, 8.0, 10.0)
    assert fivenum(np.arange(1, 12)) == (1.0, 3.5, 6.0, 8.5, 11.0)


def test_boxplot_stats_c_1_to_10_and_50() -> None:
    # boxplot.stats(c(1:10, 50)): hinges 3.5 and 8.5, whiskers 1 and 10, outlier 50.
    b = boxplot_stats([*range(1, 11), 50])
    assert (b.lower_whisker, b.lower_hinge, b.median, b.upper_hinge, b.upper_whisker) == (
        1.0, 3.5, 6.0, 8.5, 10.0,
    )  # fmt: skip
    assert b.outliers == (50.0,)
    assert b.n == 11


def test_pair_marks_and_effects() -> None:
    r = compare_two(SLEEP_1, SLEEP_2)
    # Both groups pass Shapiro-Wilk and Bartlett, so the t-test applies.
    assert r.applies == "t" and r.marks == {"t": "", "mann-whitney": ""}
    assert r.cohen_d.low < r.cohen_d.value < r.cohen_d.high
    # r = 2 U / (n1 n2) - 1 = 2 * 25.5 / 100 - 1
    assert r.rank_biserial.value == pytest.approx(-0.49)
    assert -1 <= r.rank_biserial.low < r.rank_biserial.value < r.rank_biserial.high <= 1


def test_small_groups_are_not_normal() -> None:
    a = assumptions({"x": [1.0, 2.0], "y": [3.0, 4.5, 7.0]})
    assert a.shapiro["x"] is None
    assert not a.normal


def test_anova_applies_and_tukey_follows() -> None:
    rng = np.random.default_rng(7)
    groups = {k: rng.normal(mu, 1.0, 30) for k, mu in (("a", 0.0), ("b", 0.0), ("c", 3.0))}
    o = compare_many(groups)
    if o.assumptions.hold:
        assert o.applies == "anova"
        assert o.posthoc and all(h.method == "tukey-hsd" for h in o.posthoc)
        assert 0 < o.eta_squared < 1


def test_findings_are_sentences() -> None:
    r = compare_two([17, 18, 16, 19, 17, 20], [12, 11, 13, 12, 14, 10])
    text = finding("completed tasks", r, ("STAP", "FPSP-SQ"), context="With 5 carriers")
    assert text.startswith("With 5 carriers, STAP had a higher completed tasks than FPSP-SQ")
    assert "p" in text and text.endswith(").")
    text = finding("count", compare_many(INSECT), list(INSECT))
    assert "Kruskal-Wallis p < 0.001" in text


samples = st.lists(
    st.floats(-1e3, 1e3, allow_nan=False).map(lambda v: round(v, 2)), min_size=3, max_size=25
)


@settings(max_examples=60, deadline=None)
@given(samples, samples)
def test_pvalues_in_unit_interval(a: list[float], b: list[float]) -> None:
    r = compare_two(a, b)
    for p in (r.t_p, r.u_p):
        assert np.isnan(p) or 0.0 <= p <= 1.0


@settings(max_examples=100, deadline=None)
@given(st.lists(st.floats(0.0, 1.0), min_size=1, max_size=30))
def test_holm_dominates_and_is_monotone(p: list[float]) -> None:
    adj = np.array(holm(p))
    raw = np.array(p)
    assert np.all(adj >= raw - 1e-15) and np.all(adj <= 1.0)
    order = np.argsort(raw, kind="stable")
    assert np.all(np.diff(adj[order]) >= -1e-15)


@settings(max_examples=100, deadline=None)
@given(st.lists(st.floats(-1e6, 1e6, allow_nan=False), min_size=1, max_size=40))
def test_outliers_are_exactly_beyond_whiskers(x: list[float]) -> None:
    b = boxplot_stats(x)
    reach = 1.5 * b.iqr
    expected = [v for v in x if v < b.lower_hinge - reach or v > b.upper_hinge + reach]
    assert sorted(b.outliers) == sorted(expected)
    inside = [v for v in x if v not in expected]
    assert b.lower_whisker == min(inside) and b.upper_whisker == max(inside)
    assert b.n == len(x)


@settings(max_examples=40, deadline=None)
@given(samples, samples, st.randoms(use_true_random=False))
def test_permutation_invariance(a: list[float], b: list[float], rnd: object) -> None:
    import random

    assert isinstance(rnd, random.Random)
    a2, b2 = a[:], b[:]
    rnd.shuffle(a2)
    rnd.shuffle(b2)
    r1, r2 = compare_two(a, b), compare_two(a2, b2)
    for f in ("t", "t_p", "u", "u_p"):
        v1, v2 = getattr(r1, f), getattr(r2, f)
        assert (np.isnan(v1) and np.isnan(v2)) or v1 == pytest.approx(v2, rel=1e-9, abs=1e-12)
    o1 = compare_many({"a": a, "b": b})
    o2 = compare_many({"a": a2, "b": b2})
    assert o1.h == pytest.approx(o2.h, rel=1e-9, abs=1e-12) or np.isnan(o1.h)


@pytest.mark.parametrize(
    ("medians", "means", "shape"),
    [
        ([1, 2, 3], [0, 0, 0], "rises"),
        ([3, 2, 1], [0, 0, 0], "falls"),
        ([1, 3, 2], [0, 0, 0], "peaks at 4"),
        ([3, 1, 2], [0, 0, 0], "dips at 4"),
        ([2, 2, 3], [1, 2, 3], "rises"),  # equal medians, told apart by the means
        ([2, 2, 3], [2, 2, 3], "changes"),  # a flat step is no shape
        ([1, 3, 2, 4], [0, 0, 0, 0], "changes"),  # two turns
        ([1, 2, 3, 1], [0, 0, 0, 0], "peaks at 5"),
        ([5, 1], [0, 0], "falls"),
    ],
)
def test_trend_reads_the_shape_off_the_medians(
    medians: list[float], means: list[float], shape: str
) -> None:
    levels = [str(v) for v in (3, 4, 5, 6)][: len(medians)]
    assert trend(medians, means, levels) == shape


def test_an_omnibus_finding_says_which_way() -> None:
    peak = {"3": [10, 11, 12, 11, 10.5], "4": [20, 21, 22, 21, 20.5], "5": [15, 16, 17, 16, 15.5]}
    rise = {"3": [1, 2, 1.5, 1.2, 1.7], "4": [5, 6, 5.5, 5.2, 5.7], "5": [9, 10, 9.5, 9.2, 9.7]}
    for groups, shape, verb in (
        (peak, "peaks at 4", "peaked at carriers 4"),
        (rise, "rises", "rose"),
    ):
        result = compare_many(groups)
        assert result.pvalue < 0.05 and result.trend == shape
        text = finding("completed tasks", result, [f"carriers {k}" for k in groups])
        assert text.startswith(f"Completed tasks {verb} over carriers 3, carriers 4, carriers 5")
        assert "medians " in text
    flat = compare_many({"3": [1, 2, 3], "4": [2, 1, 3], "5": [3, 2, 1]})
    assert "did not differ significantly" in finding("x", flat, ["carriers 3", "4", "5"])


def test_each_comparison_names_the_test_it_used() -> None:
    ties = compare_two([1.0, 1.0, 2.0, 3.0, 30.0], [2.0, 5.0, 6.0, 6.0, 7.0])
    assert ties.u_method == "asymptotic" and ties.applies == "mann-whitney"
    assert ties.test == "Mann-Whitney U, asymptotic, continuity corrected"
    assert "Mann-Whitney U (asymptotic, continuity corrected) p" in finding("x", ties, ("a", "b"))
    skewed = compare_two([1.0, 2.0, 3.0, 4.0, 100.0], [5.0, 6.0, 7.0, 8.0, 9.0])
    assert skewed.u_method == "exact" and skewed.applies == "mann-whitney"
    assert skewed.test == "Mann-Whitney U, exact"
    assert "Mann-Whitney U (exact) p" in finding("x", skewed, ("a", "b"))
    assert compare_two(SLEEP_1, SLEEP_2).test == "Student t"
    assert compare_many(INSECT).test == "Kruskal-Wallis"
