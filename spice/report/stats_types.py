"""Frozen result types of `spice.report.stats` (kept apart to keep modules small)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

from spice.report.stats_effects import Effect, PostHoc

ALPHA = 0.05
"""Significance level of every test and assumption check (section 5.2.1)."""


@dataclass(frozen=True)
class Assumptions:
    """Normality per group and homogeneity of variance across groups."""

    shapiro: Mapping[str, float | None]
    bartlett: float | None
    normal: bool
    homogeneous: bool

    @property
    def hold(self) -> bool:
        """True when the parametric test (t-test or ANOVA) applies."""
        return self.normal and self.homogeneous


@dataclass(frozen=True)
class PairResult:
    """Both two-sample tests, which applies, and effect sizes (a relative to b)."""

    t: float
    df: float
    t_p: float
    u: float
    """Mann-Whitney U of the first sample (R's W)."""
    u_p: float
    u_method: str
    """"exact" or "asymptotic" (normal approximation with continuity correction)."""
    applies: str
    """"t" or "mann-whitney"."""
    assumptions: Assumptions
    cohen_d: Effect
    rank_biserial: Effect
    median_a: float
    median_b: float
    n_a: int
    n_b: int

    @property
    def pvalue(self) -> float:
        """p-value of the test that applies."""
        return self.t_p if self.applies == "t" else self.u_p

    @property
    def marks(self) -> dict[str, str]:
        """`*` on the test whose assumptions fail, as in tables A.1-A.3."""
        return {"t": "" if self.applies == "t" else "*", "mann-whitney": ""}


@dataclass(frozen=True)
class OmnibusResult:
    """ANOVA and Kruskal-Wallis over several groups, effect sizes and post-hoc."""

    f: float
    f_df: tuple[float, float]
    f_p: float
    h: float
    h_df: int
    h_p: float
    applies: str
    """"anova" or "kruskal"."""
    assumptions: Assumptions
    eta_squared: float
    epsilon_squared: float
    posthoc: tuple[PostHoc, ...]
    """Tukey HSD or Dunn-Holm pairs; empty unless the applying test is significant."""
    eta_squared_ci: tuple[float, float] = (float("nan"), float("nan"))
    """95% CI of eta-squared (noncentral F, `stats_effects.eta_squared_ci`)."""
    epsilon_squared_ci: tuple[float, float] = (float("nan"), float("nan"))
    """95% CI of epsilon-squared (seeded BCa bootstrap, `stats_effects.epsilon_squared_ci`)."""

    @property
    def pvalue(self) -> float:
        """p-value of the test that applies."""
        return self.f_p if self.applies == "anova" else self.h_p

    @property
    def marks(self) -> dict[str, str]:
        """`*` on ANOVA when its assumptions fail, as in table A.4."""
        return {"anova": "" if self.applies == "anova" else "*", "kruskal": ""}
