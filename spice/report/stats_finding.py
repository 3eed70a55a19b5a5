"""Plain-language findings generated from comparison results."""

from __future__ import annotations

import math
from collections.abc import Sequence

from spice.report.stats_types import ALPHA, MW_METHODS, OmnibusResult, PairResult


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
        elif result.shift == "equal":
            verb = f"{a} and {b} differed in {metric}, with equal medians and means"
        else:
            verb = f"{a} had a {result.shift} {metric} than {b}"
        if result.applies == "t":
            test, eff = "t-test", result.cohen_d
            label = "Cohen's d"
        else:
            test, eff = f"Mann-Whitney U ({MW_METHODS[result.u_method]})", result.rank_biserial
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
    stat = f"{test} p {format_p(result.pvalue)}, {size}"
    if result.pvalue < alpha:
        medians = ", ".join(f"{m:.3g}" for m in result.medians)
        text = f"{lead}{metric} {_verb(result.trend, names)} over {groups} "
        text += f"(medians {medians}; {stat})" if medians else f"({stat})"
        pairs = [f"{h.a} vs {h.b}" for h in result.posthoc if h.pvalue < alpha]
        method = "Tukey HSD" if result.applies == "anova" else "Dunn, Holm-adjusted"
        text += (
            f"; {method} separates {', '.join(pairs)}." if pairs else "; no pair differs post hoc."
        )
    else:
        text = f"{lead}{metric} did not differ significantly across {groups} ({stat})."
    return text[0].upper() + text[1:]


def _verb(shape: str, names: Sequence[str]) -> str:
    """The trend as a verb: `rose`, `peaked at carriers 4`, `differed, not in one direction,`."""
    verbs = {"rises": "rose", "falls": "fell", "changes": "differed significantly, not in one "
             "direction,"}  # fmt: skip
    if shape in verbs:
        return verbs[shape]
    turn, _, level = shape.partition(" at ")
    named = next((n for n in names if n.split()[-1] == level), level)
    return f"{'peaked' if turn == 'peaks' else 'dipped'} at {named}"


def _ci(bounds: tuple[float, float]) -> str:
    low, high = bounds
    return "" if math.isnan(low) or math.isnan(high) else f" [{low:.2f}, {high:.2f}]"
