"""The one-paragraph plain-language finding of a metric, generated from its comparisons.

The omnibus tests come first (one sentence each, by `stats.finding`), then the
pairwise comparisons that stay significant after Holm's adjustment, then how
many did not and how many could not be computed. Every sentence carries the
Holm-adjusted p next to the raw one.
"""

from __future__ import annotations

from typing import Any

from spice.report.stats import OmnibusResult, PairResult, finding, format_p

__all__ = ["paragraph", "where_text"]

Record = dict[str, Any]


def where_text(where: dict[str, Any]) -> str:
    """`carriers = 3, origin = sim` (empty for no condition)."""
    return ", ".join(f"{k} = {v}" for k, v in where.items())


def _with_holm(sentence: str, record: Record) -> str:
    """The sentence with the comparison's Holm-adjusted p beside its raw p (first bracket)."""
    holm_p = f"Holm-adjusted p {format_p(record['holm_p'])}"
    close = sentence.find(")")
    if close < 0:
        return f"{sentence[:-1]} ({holm_p})."
    return f"{sentence[:close]}, {holm_p}{sentence[close:]}"


def paragraph(
    label: str,
    pairs: list[tuple[Record, PairResult | None]],
    omnibus: list[tuple[Record, OmnibusResult | None]],
    alpha: float,
    family: int,
) -> str:
    """A plain-language paragraph: omnibus results, then the pairs significant after Holm."""
    sentences = []
    for record, many in omnibus:
        if many is not None:
            context = f"For {where_text(record['where'])}" if record["where"] else ""
            levels = [f"{record['factor']} {lv}" for lv in record["levels"]]
            sentences.append(_with_holm(finding(label, many, levels, context, alpha), record))
    significant = [(r, res) for r, res in pairs if res is not None and r["holm_p"] < alpha]
    for record, res in significant:
        context = f"With {where_text(record['where'])}" if record["where"] else ""
        names = (str(record["a"]), str(record["b"]))
        sentences.append(_with_holm(finding(label, res, names, context, alpha), record))
    computed = sum(res is not None for _, res in pairs)
    rest = computed - len(significant)
    if computed:
        lead = "None" if not significant else f"The other {rest}"
        verb = "was" if (rest == 1 and significant) or not significant else "were"
        sentences.append(
            f"{lead} of the {computed} pairwise comparisons {verb} significant after Holm's "
            f"adjustment over the {family} tests of this metric."
            if not significant
            else f"{lead} of the {computed} pairwise comparisons {verb} not significant "
            f"after Holm's adjustment over the {family} tests of this metric."
        )
    skipped = sum(res is None for _, res in [*pairs, *omnibus])
    if skipped:
        sentences.append(f"{skipped} comparisons could not be computed (see the tables).")
    if not sentences:
        return f"No comparison of {label} could be made: no factor varies between the runs."
    return " ".join(sentences)
