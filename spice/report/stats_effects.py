"""Effect sizes with confidence intervals, and Dunn's post-hoc test.

Kept apart from `stats` so each module stays small; all functions are pure.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from scipy import stats as sps
from scipy.optimize import brentq
from statsmodels.stats.multitest import multipletests

Z975 = float(sps.norm.ppf(0.975))


@dataclass(frozen=True)
class Effect:
    """An effect size with its 95% confidence interval and how it was computed."""

    name: str
    value: float
    low: float
    high: float


@dataclass(frozen=True)
class PostHoc:
    """One pairwise post-hoc comparison after a significant omnibus test."""

    a: str
    b: str
    statistic: float
    pvalue: float
    """Adjusted p-value (Tukey's studentized range, or Holm for Dunn)."""
    method: str


def holm(pvalues: Sequence[float] | np.ndarray) -> tuple[float, ...]:
    """Holm-adjusted p-values, in the input order (statsmodels `multipletests`)."""
    p = np.asarray(pvalues, dtype=float)
    if p.size == 0:
        return ()
    adjusted = multipletests(p, method="holm")[1]
    return tuple(float(v) for v in adjusted)


def cohens_d(a: np.ndarray, b: np.ndarray) -> Effect:
    """Cohen's d (a - b over the pooled SD) with the normal-approximation 95% CI.

    The CI uses the large-sample SE sqrt((n1+n2)/(n1 n2) + d^2 / (2 (n1+n2)))
    (Hedges & Olkin 1985); the noncentral-t interval is narrower only for tiny n
    and needs a root search, which the report does not justify.
    """
    n1, n2 = a.size, b.size
    pooled = ((n1 - 1) * a.var(ddof=1) + (n2 - 1) * b.var(ddof=1)) / (n1 + n2 - 2)
    diff = float(a.mean() - b.mean())
    if pooled <= 0:
        d = 0.0 if diff == 0 else math.copysign(math.inf, diff)
    else:
        d = diff / math.sqrt(pooled)
    se = math.sqrt((n1 + n2) / (n1 * n2) + d * d / (2 * (n1 + n2)))
    return Effect("cohen_d", d, d - Z975 * se, d + Z975 * se)


def rank_biserial(u_a: float, n1: int, n2: int) -> Effect:
    """Rank-biserial r = 2 U_a / (n1 n2) - 1 (positive when `a` tends to be larger).

    The 95% CI is `auc_ci` of theta = U_a / (n1 n2) (r = 2 theta - 1), mapped to r.
    """
    theta = u_a / (n1 * n2)
    low, high = auc_ci(theta, n1, n2)
    return Effect("rank_biserial", 2.0 * theta - 1.0, 2.0 * low - 1.0, 2.0 * high - 1.0)


def auc_ci(theta: float, n1: int, n2: int) -> tuple[float, float]:
    """95% CI of theta = P(A > B) + P(A = B) / 2 by Newcombe's (2006) method 5.

    Why this interval: the runs of a campaign are often fully separated (every
    STAP run slower than every FPSP run), theta = 1. A Fisher-z interval of r
    clipped at 1 then collapses to [1, 1], and a bootstrap does too (every
    resample of separated samples is separated). Newcombe's score-type interval
    keeps the boundary honest: the bounds are the thetas whose own
    Hanley-McNeil variance puts the estimate at z standard errors,

        (theta_hat - theta)^2 = z^2 V(theta),
        V(theta) = theta (1 - theta) [1 + (N* - 1) ((1 - theta) / (2 - theta)
                   + theta / (1 + theta))] / (n1 n2),  N* = (n1 + n2) / 2 - 1,

    so at theta_hat = 1 the upper bound is 1 and the lower one is below it, the
    less so the more runs. Closed-form up to a root search, deterministic, and
    with coverage near 95% for small samples (Newcombe 2006, Part 2, Table II).
    """
    n_star = (n1 + n2) / 2.0 - 1.0

    def excess(t: float) -> float:
        var = t * (1 - t) * (1 + (n_star - 1) * ((1 - t) / (2 - t) + t / (1 + t))) / (n1 * n2)
        return (theta - t) ** 2 - Z975 * Z975 * var

    # excess is negative at theta (for 0 < theta < 1) and positive at the far end
    # of each side unless theta is that end: one root on each side.
    inner = 1e-12  # off the boundary, where excess is 0 when theta is there
    low = 0.0 if theta <= 0 else float(brentq(excess, 0.0, min(theta, 1 - inner), xtol=1e-12))
    high = 1.0 if theta >= 1 else float(brentq(excess, max(theta, inner), 1.0, xtol=1e-12))
    return (low, high)


def eta_squared(groups: Sequence[np.ndarray]) -> float:
    """Share of the total sum of squares between groups (one-way ANOVA)."""
    allv = np.concatenate(groups)
    grand = allv.mean()
    ss_total = float(((allv - grand) ** 2).sum())
    ss_between = float(sum(g.size * (g.mean() - grand) ** 2 for g in groups))
    return ss_between / ss_total if ss_total > 0 else 0.0


def eta_squared_ci(f: float, df1: float, df2: float) -> tuple[float, float]:
    """The 95% CI of a one-way ANOVA's eta-squared, from its F by the noncentral F.

    Steiger (2004): the noncentrality parameters lambda for which the observed F
    is the 97.5th and the 2.5th percentile of F(df1, df2, lambda) bound lambda,
    and eta-squared = lambda / (lambda + df1 + df2 + 1); a bound whose lambda
    would be negative is 0. R's effectsize::F_to_eta2 with alternative =
    "two.sided". (nan, nan) when F is not a finite number.
    """
    if not math.isfinite(f) or f < 0:
        return (math.nan, math.nan)
    n = df1 + df2 + 1

    def bound(tail: float) -> float:
        def below(lam: float) -> float:
            return float(sps.ncf.cdf(f, df1, df2, lam)) - tail

        if below(0.0) <= 0:  # F is small enough that lambda = 0 already puts it there
            return 0.0
        high = max(10.0, 2.0 * f * df1)
        while below(high) > 0:
            high *= 2.0
        lam = float(brentq(below, 0.0, high, xtol=1e-10, rtol=1e-10))
        return lam / (lam + n)

    return (bound(0.975), bound(0.025))


def epsilon_squared(h: float, n: int) -> float:
    """Kruskal-Wallis epsilon-squared H / ((n^2 - 1) / (n + 1)) (Tomczak & Tomczak 2014)."""
    return h / ((n * n - 1) / (n + 1)) if n > 1 else math.nan


#: Bootstrap resamples for epsilon-squared's CI, and the fixed seed that makes the
#: interval the same every time for the same data.
BOOTSTRAP_RESAMPLES = 2000
BOOTSTRAP_SEED = 2023


def epsilon_squared_ci(groups: Sequence[np.ndarray]) -> tuple[float, float]:
    """The 95% BCa bootstrap CI of epsilon-squared, each group resampled alone.

    Kruskal-Wallis has no closed-form interval; R's effectsize bootstraps one
    too. `scipy.stats.bootstrap` with BCa: resampling inflates H, and the
    percentile interval of a small campaign can miss its own estimate; BCa
    corrects for that bias. Seeded (`BOOTSTRAP_SEED`), so the same data give
    the same interval; H is worked out for all resamples at once (`kruskal_h`,
    tie-corrected as scipy's). (nan, nan) where it is not defined.
    """
    n = sum(g.size for g in groups)
    if n < 2 or len(groups) < 2:
        return (math.nan, math.nan)
    scale = (n * n - 1) / (n + 1)

    def statistic(*samples: np.ndarray, axis: int = -1) -> np.ndarray:
        eta: np.ndarray = kruskal_h([np.moveaxis(x, axis, -1) for x in samples]) / scale
        return eta

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # degenerate resamples: reported as nan below
        result = sps.bootstrap(
            tuple(groups),
            statistic,
            vectorized=True,
            n_resamples=BOOTSTRAP_RESAMPLES,
            method="BCa",
            rng=np.random.default_rng(BOOTSTRAP_SEED),
        )
    low, high = (float(b) for b in result.confidence_interval)
    if not (math.isfinite(low) and math.isfinite(high)):
        return (math.nan, math.nan)
    return (low, high)


def kruskal_h(groups: Sequence[np.ndarray]) -> np.ndarray:
    """Kruskal-Wallis H, tie-corrected, along the last axis of each group's array.

    Each group is an array (..., n_i) of samples with the same leading shape;
    the result has that shape. nan where all values of a sample are tied.
    """
    sizes = [g.shape[-1] for g in groups]
    values = np.concatenate(groups, axis=-1)
    big_n = values.shape[-1]
    ranks = sps.rankdata(values, axis=-1)
    sums = np.add.reduceat(ranks, np.cumsum([0, *sizes[:-1]]), axis=-1)
    h = 12.0 / (big_n * (big_n + 1)) * (sums**2 / np.array(sizes)).sum(axis=-1)
    h -= 3.0 * (big_n + 1)
    # Ties: sum of t^3 - t over each run of equal values, in sorted order.
    ordered = np.sort(values, axis=-1)
    starts = np.ones(ordered.shape, dtype=bool)
    starts[..., 1:] = ordered[..., 1:] != ordered[..., :-1]
    run = np.cumsum(starts, axis=-1)  # 1-based run number within each sample
    flat_run = run.reshape(-1, big_n) + (np.arange(run.size // big_n) * (big_n + 1))[:, None]
    t = np.bincount(flat_run.ravel()).astype(float)
    per = np.bincount(
        np.repeat(np.arange(run.size // big_n), big_n + 1)[: t.size], weights=t**3 - t
    )
    ties = per.reshape(run.shape[:-1]) if run.ndim > 1 else per[0]
    correction = 1.0 - ties / (big_n**3 - big_n)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(correction > 0, h / correction, np.nan)


def dunn(groups: Mapping[str, np.ndarray]) -> tuple[PostHoc, ...]:
    """Dunn's (1964) test: rank-mean z with tie correction, two-sided, Holm-adjusted.

    z = (Rbar_i - Rbar_j) / sqrt((N(N+1)/12 - sum(t^3 - t) / (12 (N-1))) (1/n_i + 1/n_j)),
    the same statistic as R's dunn.test / FSA::dunnTest.
    """
    names = list(groups)
    allv = np.concatenate([groups[k] for k in names])
    ranks = sps.rankdata(allv)
    big_n = allv.size
    _, ties = np.unique(allv, return_counts=True)
    tie_term = float((ties**3 - ties).sum()) / (12.0 * (big_n - 1))
    var0 = big_n * (big_n + 1) / 12.0 - tie_term
    means: dict[str, float] = {}
    start = 0
    for k in names:
        size = groups[k].size
        means[k] = float(ranks[start : start + size].mean())
        start += size
    pairs, zs, raw = [], [], []
    for i, a in enumerate(names):
        for b in names[i + 1 :]:
            se = math.sqrt(var0 * (1 / groups[a].size + 1 / groups[b].size))
            z = (means[a] - means[b]) / se if se > 0 else 0.0
            pairs.append((a, b))
            zs.append(z)
            raw.append(float(2 * sps.norm.sf(abs(z))))
    adj = holm(raw)
    return tuple(
        PostHoc(a, b, z, p, "dunn-holm") for (a, b), z, p in zip(pairs, zs, adj, strict=True)
    )


def tukey(groups: Mapping[str, np.ndarray]) -> tuple[PostHoc, ...]:
    """Tukey's HSD (scipy.stats.tukey_hsd); statistic is the mean difference a - b."""
    names = list(groups)
    res = sps.tukey_hsd(*[groups[k] for k in names])
    out = []
    for i, a in enumerate(names):
        for j in range(i + 1, len(names)):
            stat, p = float(res.statistic[i, j]), float(res.pvalue[i, j])
            out.append(PostHoc(a, names[j], stat, p, "tukey-hsd"))
    return tuple(out)
