"""Plain-language findings generated from comparison results."""

from __future__ import annotations

import math
from collections.abc import Sequence

from spice.report.stats_types import ALPHA, OmnibusResult, PairResult


def format_p(p: float) -> str:
    """p-value as in appendix A: three decimals, "< 0.001" below that."""
    return "< 0.001" if p < 0.001 else f"= {p:.3f}"


def finding(
    metric: str,
    result: PairResult | OmnibusResult,
    names: Sequence[str] = ("a", "b"),
    context: str = "",
    alpha: float = ALPHA,
) -> str:
    """One plain-language sentence about `result`, generated from its numbers.

    `names` are the compared systems (pair) and `context` a leading phrase such
    as "With 5 carriers".
    """
    lead = f"{context}, " if context else ""
    if isinstance(result, PairResult):
        a, b = names[0], names[1]
        sig = result.pvalue < alpha
        if not sig:
            verb = f"{a} and {b} did not differ significantly in {metric}"
        elif result.median_a > result.median_b or (
            result.median_a == result.median_b and result.cohen_d.value > 0
        ):
            verb = f"{a} had a higher {metric} than {b}"
        else:
            verb = f"{a} had a lower {metric} than {b}"
        if result.applies == "t":
            test, eff = "t-test", result.cohen_d
            label = "Cohen's d"
        else:
            test, eff = "Mann-Whitney", result.rank_biserial
            label = "rank-biserial r"
        text = (
            f"{lead}{verb} (median {result.median_a:.3g} vs {result.median_b:.3g}, "
            f"{test} p {format_p(result.pvalue)}, {label} = {eff.value:.2f} "
            f"[{eff.low:.2f}, {eff.high:.2f}])."
        )
        return text[0].upper() + text[1:]
    test = "ANOVA" if result.applies == "anova" else "Kruskal-Wallis"
    size = (
        f"eta-squared = {result.eta_squared:.2f}{_ci(result.eta_squared_ci)}"
        if result.applies == "anova"
        else f"epsilon-squared = {result.epsilon_squared:.2f}{_ci(result.epsilon_squared_ci)}"
    )
    groups = ", ".join(names) if names != ("a", "b") else "the groups"
    if result.pvalue < alpha:
        stat = f"{test} p {format_p(result.pvalue)}, {size}"
        text = f"{lead}{metric} differed significantly across {groups} ({stat})"
        pairs = [f"{h.a} vs {h.b}" for h in result.posthoc if h.pvalue < alpha]
        method = "Tukey HSD" if result.applies == "anova" else "Dunn, Holm-adjusted"
        text += (
            f"; {method} separates {', '.join(pairs)}." if pairs else "; no pair differs post hoc."
        )
    else:
        stat = f"{test} p {format_p(result.pvalue)}, {size}"
        text = f"{lead}{metric} did not differ significantly across {groups} ({stat})."
    return text[0].upper() + text[1:]


def _ci(bounds: tuple[float, float]) -> str:
    low, high = bounds
    return "" if math.isnan(low) or math.isnan(high) else f" [{low:.2f}, {high:.2f}]"
