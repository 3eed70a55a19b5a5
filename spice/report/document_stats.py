"""The statistics of one metric: groups, boxes, assumptions, comparisons, Holm, a finding.

Groups are the runs with one combination of every factor's levels (a box of
the figure). Comparisons follow the report (section 5.2.1, appendix A):

- every text factor (strategy) pair by pair at each combination of the other
  factors' levels (carriers): Student t and Mann-Whitney U, tables A.1-A.3;
- every numeric factor (carriers) across its levels within each combination
  of the others (strategy): one-way ANOVA and Kruskal-Wallis, table A.4,
  with Tukey HSD or Dunn after a significant omnibus test.

The family for Holm's adjustment is every comparison of the metric: the p of
the test whose assumptions hold, one per pair and one per omnibus test.
Runs whose metric is None are left out of every group and counted. What
cannot be computed is None with the reason in `reason` or `notes`:

- a comparison with a group of fewer than 2 values, or with every value equal
  (no test is defined: the U test's variance and the F ratio's are zero);
- the t-test or ANOVA when every group is constant (an infinite statistic);
- Shapiro-Wilk of a group of fewer than 3 values or all equal values, and
  Bartlett when a group has fewer than 2 values or no spread (see `stats`).
"""

from __future__ import annotations

import itertools
import math
import warnings
from collections.abc import Sequence
from typing import Any

import numpy as np

from spice.report.document_data import Dataset, Factor, Level, level_key
from spice.report.document_finding import paragraph, where_text
from spice.report.stats import (
    ALPHA,
    OmnibusResult,
    PairResult,
    assumptions,
    boxplot_stats,
    compare_many,
    compare_two,
    holm,
)

__all__ = ["LABELS", "analyse_metric", "label_of", "where_text"]

#: The report's names and units of the metrics; others are shown by column name.
LABELS: dict[str, tuple[str, str]] = {
    "tasks_completed": ("completed tasks", ""),
    "mean_task_time_s": ("average time per task", "s"),
    "mean_cycle_time_s": ("average cycle time", "s"),
    "mean_occupancy_pct": ("average workstation occupancy", "%"),
    "mean_enqueued_time_s": ("average enqueued time", "s"),
    "contacts": ("contacts", ""),
    "errors": ("errors", ""),
}

Record = dict[str, Any]


def label_of(metric: str) -> str:
    """The metric's name in prose."""
    return LABELS.get(metric, (metric.replace("_", " "), ""))[0]


def analyse_metric(data: Dataset, metric: str, alpha: float = ALPHA) -> Record:
    """The JSON-ready statistics of `metric` over the runs of `data`."""
    values: dict[tuple[Level, ...], list[float]] = {}
    missing: list[str] = []
    names = [f.name for f in data.factors]
    for run in data.runs:
        key = tuple(run.levels[n] for n in names)
        values.setdefault(key, [])
        value = run.metrics[metric]
        if value is None:
            missing.append(run.run_id)
        else:
            values[key].append(float(value))
    cells = sorted(values, key=lambda k: tuple(level_key(v) for v in k))
    arrays = {c: np.asarray(values[c], dtype=float) for c in cells}
    notes: list[str] = []
    if missing:
        notes.append(
            f"{len(missing)} of {len(data.runs)} runs have no {label_of(metric)} (None: nothing "
            "to average in the window) and are left out of every group."
        )
    across = assumptions({_cell_label(names, c): a for c, a in arrays.items() if a.size})
    groups = [_group(names, c, arrays[c], across.shapiro) for c in cells]
    if across.bartlett is None and len(cells) > 1:
        notes.append(
            "Bartlett's test across groups is not computable: a group has fewer than 2 values "
            "or no spread."
        )
    pairs: list[tuple[Record, PairResult | None]] = []
    omnibus: list[tuple[Record, OmnibusResult | None]] = []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # degenerate cases are reported below
        for factor in data.factors:
            for where, sub in _strata(data.factors, factor, arrays):
                if factor.numeric:
                    omnibus.append(_omnibus(factor, where, sub, alpha))
                else:
                    pairs.extend(_pair(factor, where, a, b, sub, alpha) for a, b in _pairs(sub))
    family = [r for r, _ in [*pairs, *omnibus] if r["p"] is not None]
    for record, adjusted in zip(family, holm([r["p"] for r in family]), strict=True):
        record["holm_p"] = adjusted
    unit = LABELS.get(metric, ("", ""))[1]
    return {
        "name": metric,
        "label": label_of(metric),
        "unit": unit,
        "runs": len(data.runs),
        "missing": {"count": len(missing), "runs": missing},
        "groups": groups,
        "bartlett_p": across.bartlett,
        "pairs": [r for r, _ in pairs],
        "omnibus": [r for r, _ in omnibus],
        "holm_family": len(family),
        "finding": paragraph(label_of(metric), pairs, omnibus, alpha, len(family)),
        "notes": notes,
    }


def _cell_label(names: Sequence[str], cell: tuple[Level, ...]) -> str:
    return ", ".join(f"{n}={v}" for n, v in zip(names, cell, strict=True)) or "all runs"


def _group(names: Sequence[str], cell: tuple[Level, ...], x: np.ndarray, shapiro: Any) -> Record:
    box = None
    if x.size:
        b = boxplot_stats(x)
        box = {
            "lower_whisker": b.lower_whisker,
            "lower_hinge": b.lower_hinge,
            "median": b.median,
            "upper_hinge": b.upper_hinge,
            "upper_whisker": b.upper_whisker,
            "outliers": list(b.outliers),
        }
    return {
        "levels": dict(zip(names, cell, strict=True)),
        "n": int(x.size),
        "mean": float(x.mean()) if x.size else None,
        "box": box,
        "shapiro_p": shapiro.get(_cell_label(names, cell)),
    }


def _strata(
    factors: Sequence[Factor], factor: Factor, arrays: dict[tuple[Level, ...], np.ndarray]
) -> list[tuple[dict[str, Level], dict[Level, np.ndarray]]]:
    """Each combination of the other factors' levels, with `factor`'s groups in it."""
    i = factors.index(factor)
    others = [f.name for f in factors if f is not factor]
    strata: dict[tuple[Level, ...], dict[Level, np.ndarray]] = {}
    for cell, x in arrays.items():
        rest = cell[:i] + cell[i + 1 :]
        strata.setdefault(rest, {})[cell[i]] = x
    out = []
    for rest in sorted(strata, key=lambda k: tuple(level_key(v) for v in k)):
        sub = {lv: strata[rest][lv] for lv in sorted(strata[rest], key=level_key)}
        out.append((dict(zip(others, rest, strict=True)), sub))
    return out


def _pairs(sub: dict[Level, np.ndarray]) -> list[tuple[Level, Level]]:
    return list(itertools.combinations(sub, 2))


def _why_not(groups: dict[Level, np.ndarray], factor: str) -> str | None:
    small = [str(k) for k, x in groups.items() if x.size < 2]
    if small:
        return f"fewer than 2 values for {factor} = {', '.join(small)}"
    allv = np.concatenate(list(groups.values()))
    if np.ptp(allv) == 0:
        return f"all {allv.size} values are equal ({allv[0]:g})"
    return None


def _assumption_record(result: PairResult | OmnibusResult) -> Record:
    a = result.assumptions
    return {
        "shapiro_p": dict(a.shapiro),
        "bartlett_p": a.bartlett,
        "normal": a.normal,
        "homogeneous": a.homogeneous,
    }


def _pair(
    factor: Factor,
    where: dict[str, Level],
    a: Level,
    b: Level,
    sub: dict[Level, np.ndarray],
    alpha: float,
) -> tuple[Record, PairResult | None]:
    x, y = sub[a], sub[b]
    record: Record = {"factor": factor.name, "a": a, "b": b, "where": where}
    record["n"] = [int(x.size), int(y.size)]
    reason = _why_not({a: x, b: y}, factor.name)
    record["reason"] = reason
    if reason is not None:
        record.update(p=None, holm_p=None)
        return record, None
    r = compare_two(x, y, (str(a), str(b)), alpha)
    t_ok = not (np.ptp(x) == 0 and np.ptp(y) == 0)  # pooled variance 0: t is infinite
    record.update(
        t={"statistic": r.t if t_ok else None, "df": r.df, "p": r.t_p if t_ok else None},
        mann_whitney={"u": r.u, "p": r.u_p, "method": r.u_method},
        applies=r.applies,
        test=r.test,
        marks={"t": r.marks["t"], "mann_whitney": r.marks["mann-whitney"]},
        assumptions=_assumption_record(r),
        # Cohen's d divides by the pooled SD: undefined (infinite) when it is 0.
        effects={
            "cohen_d": _effect(r.cohen_d) if t_ok else None,
            "rank_biserial": _effect(r.rank_biserial),
        },
        medians=[r.median_a, r.median_b],
        means=[float(x.mean()), float(y.mean())],
        # a against b (medians, then means), and that as a direction when significant.
        shift=r.shift,
        direction=r.shift if r.pvalue < alpha else "none",
        p=r.pvalue,
        holm_p=None,
    )
    return record, r


def _omnibus(
    factor: Factor, where: dict[str, Level], sub: dict[Level, np.ndarray], alpha: float
) -> tuple[Record, OmnibusResult | None]:
    record: Record = {"factor": factor.name, "levels": list(sub), "where": where}
    record["n"] = [int(x.size) for x in sub.values()]
    reason = _why_not(sub, factor.name) if len(sub) > 1 else f"only one level of {factor.name}"
    record["reason"] = reason
    if reason is not None:
        record.update(p=None, holm_p=None)
        return record, None
    by_label = {str(k): k for k in sub}
    r = compare_many({str(k): x for k, x in sub.items()}, alpha)
    f_ok = not all(np.ptp(x) == 0 for x in sub.values())  # no spread within: F infinite
    record.update(
        anova={
            "f": r.f if f_ok else None,
            "df": list(r.f_df),
            "p": r.f_p if f_ok else None,
        },
        kruskal={"h": r.h, "df": r.h_df, "p": r.h_p},
        applies=r.applies,
        test=r.test,
        medians=list(r.medians),
        means=list(r.means),
        # The shape of the medians; a direction only when the applying test is significant.
        trend=r.trend,
        direction=r.trend if r.pvalue < alpha else "none",
        marks=r.marks,
        assumptions=_assumption_record(r),
        effects={
            "eta_squared": r.eta_squared,
            "eta_squared_ci": _bounds(r.eta_squared_ci) if f_ok else None,
            "epsilon_squared": r.epsilon_squared,
            "epsilon_squared_ci": _bounds(r.epsilon_squared_ci),
        },
        posthoc=[
            {
                "a": by_label[h.a],
                "b": by_label[h.b],
                "statistic": h.statistic,
                "p": h.pvalue,
                "method": h.method,
            }
            for h in r.posthoc
        ],
        p=r.pvalue,
        holm_p=None,
    )
    return record, r


def _effect(e: Any) -> Record:
    return {"value": e.value, "low": e.low, "high": e.high}


def _bounds(ci: tuple[float, float]) -> list[float] | None:
    """A CI for the JSON report: [low, high], or None where it is not defined."""
    low, high = ci
    return None if math.isnan(low) or math.isnan(high) else [low, high]
