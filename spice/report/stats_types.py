"""Frozen result types of `spice.report.stats` (kept apart to keep modules small)."""

from __future__ import annotations

import itertools
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from spice.report.stats_effects import Effect, PostHoc

ALPHA = 0.05
"""Significance level of every test and assumption check (section 5.2.1)."""

#: How a Mann-Whitney p was computed, by `PairResult.u_method`: scipy's exact null
#: distribution ignores the continuity correction, only the normal approximation has one.
MW_METHODS = {"exact": "exact", "asymptotic": "asymptotic, continuity corrected"}
#: The omnibus tests by `OmnibusResult.applies` (Kruskal-Wallis: chi-squared approximation).
OMNIBUS_TESTS = {"anova": "one-way ANOVA", "kruskal": "Kruskal-Wallis"}


def trend(medians: Sequence[float], means: Sequence[float], levels: Sequence[str]) -> str:
    """The shape of a metric over ordered levels, read off the group medians.

    `rises` or `falls` when every step goes up or every one down; `peaks at L`
    or `dips at L` when the steps go one way up to level L and the other way
    after it; `changes` for anything else (a flat step, or more than one
    turn). Two groups with equal medians are told apart by their means, as one
    reads a box plot with its means marked; the report's sentences ("four
    robots completed the most tasks", "increases with the number of robots")
    are such shapes, read off its figures' medians.
    """
    keys = list(zip(medians, means, strict=True))
    steps = [(b > a) - (b < a) for a, b in itertools.pairwise(keys)]
    if not steps or 0 in steps:
        return "changes"
    if all(s > 0 for s in steps):
        return "rises"
    if all(s < 0 for s in steps):
        return "falls"
    turns = [i for i in range(1, len(steps)) if steps[i] != steps[i - 1]]
    if len(turns) == 1:
        return f"{'peaks' if steps[0] > 0 else 'dips'} at {levels[turns[0]]}"
    return "changes"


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
    """"exact" or "asymptotic" (normal approximation with tie and continuity correction)."""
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
    def shift(self) -> str:
        """`higher` or `lower`: a's median against b's, by the means (the sign of Cohen's d)
        where the medians are equal; `equal` where both are."""
        diff = self.median_a - self.median_b or self.cohen_d.value
        return "higher" if diff > 0 else "lower" if diff < 0 else "equal"

    @property
    def test(self) -> str:
        """The test whose p is `pvalue`, named as it was computed."""
        if self.applies == "t":
            return "Student t"
        return f"Mann-Whitney U, {MW_METHODS[self.u_method]}"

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
    levels: tuple[str, ...] = ()
    """The groups' names, in the order given (carrier counts ascending)."""
    medians: tuple[float, ...] = ()
    means: tuple[float, ...] = ()

    @property
    def trend(self) -> str:
        """The shape of the medians over the levels (`trend`): `rises`, `peaks at 4`, ..."""
        return trend(self.medians, self.means, self.levels)

    @property
    def pvalue(self) -> float:
        """p-value of the test that applies."""
        return self.f_p if self.applies == "anova" else self.h_p

    @property
    def test(self) -> str:
        """The test whose p is `pvalue`."""
        return OMNIBUS_TESTS[self.applies]

    @property
    def marks(self) -> dict[str, str]:
        """`*` on ANOVA when its assumptions fail, as in table A.4."""
        return {"anova": "" if self.applies == "anova" else "*", "kruskal": ""}
