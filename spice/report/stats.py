"""Statistical comparisons of the report's section 5.2.1 and appendix A.

The protocol: Shapiro-Wilk per group for normality, Bartlett across groups for
homogeneity of variance (both at alpha = 0.05). Two samples: Student's t-test
when both hold, else Mann-Whitney-Wilcoxon (the report says "with continuity
correction"; that applies to its normal approximation only, see below). More
samples: one-way ANOVA when both hold, else Kruskal-Wallis. Like tables A.1-A.4
both tests are always reported and the one whose assumptions fail is marked `*`;
each result names the test it used (`PairResult.test`: `exact` or `asymptotic,
continuity corrected` for Mann-Whitney).

Choices, made to match R where the report's numbers came from:

- A group with fewer than 3 values has no Shapiro-Wilk p (None) and counts as
  not normal, so the rank-based test applies. Bartlett needs >= 2 values per
  group with non-zero variance in some group; otherwise its p is None and the
  groups count as not homogeneous.
- Mann-Whitney follows R's `wilcox.test(correct = TRUE)` default: the exact
  distribution when both samples have fewer than 50 values and there are no
  ties (no continuity correction: there is nothing to correct), else the
  normal approximation with tie and continuity correction.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from numpy.typing import ArrayLike
from scipy import stats as sps

from spice.report.stats_box import BoxStats, boxplot_stats, fivenum
from spice.report.stats_effects import (
    Effect,
    PostHoc,
    cohens_d,
    dunn,
    epsilon_squared,
    epsilon_squared_ci,
    eta_squared,
    eta_squared_ci,
    holm,
    rank_biserial,
    tukey,
)
from spice.report.stats_finding import finding, format_p
from spice.report.stats_types import ALPHA, Assumptions, OmnibusResult, PairResult, trend

EXACT_LIMIT = 50
"""R's wilcox.test uses the exact distribution below this size when there are no ties."""

__all__ = [
    "ALPHA",
    "Assumptions",
    "BoxStats",
    "Effect",
    "OmnibusResult",
    "PairResult",
    "PostHoc",
    "assumptions",
    "boxplot_stats",
    "compare_many",
    "compare_two",
    "finding",
    "fivenum",
    "format_p",
    "holm",
    "trend",
]


def _arrays(groups: Mapping[str, ArrayLike]) -> dict[str, np.ndarray]:
    out: dict[str, np.ndarray] = {}
    for name, values in groups.items():
        x = np.asarray(values, dtype=float).ravel()
        out[str(name)] = x[np.isfinite(x)]
    return out


def _shapiro(x: np.ndarray) -> float | None:
    # scipy returns p = 1 for constant data with a warning; R refuses. Treat as
    # not computable so identical values never pass as "normal".
    if x.size < 3 or np.ptp(x) == 0:
        return None
    return float(sps.shapiro(x).pvalue)


def assumptions(groups: Mapping[str, ArrayLike], alpha: float = ALPHA) -> Assumptions:
    """Shapiro-Wilk p per group and Bartlett p across groups, with flags at `alpha`."""
    arrs = _arrays(groups)
    shapiro = {k: _shapiro(v) for k, v in arrs.items()}
    normal = bool(shapiro) and all(p is not None and p >= alpha for p in shapiro.values())
    bart: float | None = None
    values = list(arrs.values())
    if len(values) >= 2 and all(v.size >= 2 for v in values):
        variances = [v.var(ddof=1) for v in values]
        if all(s > 0 for s in variances):
            bart = float(sps.bartlett(*values).pvalue)
    homogeneous = bart is not None and bart >= alpha
    return Assumptions(shapiro, bart, normal, homogeneous)


def mann_whitney(a: np.ndarray, b: np.ndarray) -> tuple[float, float, str]:
    """U of `a`, two-sided p and method, chosen as R's `wilcox.test(correct=TRUE)`."""
    ties = np.unique(np.concatenate([a, b])).size < a.size + b.size
    method = "exact" if not ties and a.size < EXACT_LIMIT and b.size < EXACT_LIMIT else "asymptotic"
    res = sps.mannwhitneyu(a, b, use_continuity=True, alternative="two-sided", method=method)
    return float(res.statistic), float(min(1.0, res.pvalue)), method


def compare_two(
    a: ArrayLike, b: ArrayLike, names: tuple[str, str] = ("a", "b"), alpha: float = ALPHA
) -> PairResult:
    """Student t-test and Mann-Whitney U of `a` against `b`, both reported.

    The t-test applies when both samples pass Shapiro-Wilk and Bartlett; effect
    sizes are signed so positive means `a` is larger.
    """
    arrs = _arrays({names[0]: a, names[1]: b})
    x, y = arrs[names[0]], arrs[names[1]]
    if x.size < 2 or y.size < 2:
        raise ValueError("compare_two needs at least two values per sample")
    checks = assumptions(arrs, alpha)
    tt = sps.ttest_ind(x, y, equal_var=True)
    u, u_p, method = mann_whitney(x, y)
    return PairResult(
        t=float(tt.statistic),
        df=float(x.size + y.size - 2),
        t_p=float(tt.pvalue),
        u=u,
        u_p=u_p,
        u_method=method,
        applies="t" if checks.hold else "mann-whitney",
        assumptions=checks,
        cohen_d=cohens_d(x, y),
        rank_biserial=rank_biserial(u, x.size, y.size),
        median_a=float(np.median(x)),
        median_b=float(np.median(y)),
        n_a=int(x.size),
        n_b=int(y.size),
    )


def compare_many(groups: Mapping[str, ArrayLike], alpha: float = ALPHA) -> OmnibusResult:
    """One-way ANOVA and Kruskal-Wallis over `groups`, plus a post-hoc when significant.

    Tukey HSD follows a significant ANOVA, Dunn's test (Holm-adjusted) a
    significant Kruskal-Wallis; which one depends on the assumptions.
    """
    arrs = _arrays(groups)
    if len(arrs) < 2 or any(v.size < 2 for v in arrs.values()):
        raise ValueError("compare_many needs two or more groups of at least two values")
    values = list(arrs.values())
    checks = assumptions(arrs, alpha)
    f = sps.f_oneway(*values)
    kw = sps.kruskal(*values)
    n = sum(v.size for v in values)
    applies = "anova" if checks.hold else "kruskal"
    p = float(f.pvalue) if applies == "anova" else float(kw.pvalue)
    posthoc: tuple[PostHoc, ...] = ()
    if p < alpha:
        posthoc = tukey(arrs) if applies == "anova" else dunn(arrs)
    return OmnibusResult(
        f=float(f.statistic),
        f_df=(float(len(values) - 1), float(n - len(values))),
        f_p=float(f.pvalue),
        h=float(kw.statistic),
        h_df=len(values) - 1,
        h_p=float(kw.pvalue),
        applies=applies,
        assumptions=checks,
        eta_squared=eta_squared(values),
        epsilon_squared=epsilon_squared(float(kw.statistic), n),
        posthoc=posthoc,
        eta_squared_ci=eta_squared_ci(float(f.statistic), len(values) - 1, n - len(values)),
        epsilon_squared_ci=epsilon_squared_ci(values),
        levels=tuple(arrs),
        medians=tuple(float(np.median(v)) for v in values),
        means=tuple(float(v.mean()) for v in values),
    )
