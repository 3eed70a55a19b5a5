"""How far a candidate's campaign is from the target: one number, made of named terms.

Two kinds of term, each averaged, then weighted (`target.weights`):

- **errors**: per group (strategy x carriers) and error category, the squared
  difference of log(1 + count) between the candidate's count, scaled to the
  target's exposure (its runs x their length), and the target's. Logs, as a
  count of 28 against 14 is as wrong as 4 against 2; the 1 keeps zeros finite.
- **metrics**: against a reference's findings (the report's section 5.2.1), a
  hinge on the standardised difference d of the groups' means (Cohen's d with
  the pooled standard deviation): a finding that a is higher than b costs
  (d_crit - d)^2 while d < d_crit, where d_crit is the smallest d a t-test
  with the reference's group size finds significant; a finding of no
  difference costs (|d| - d_crit)^2 beyond it; omnibus shapes are hinges on
  the steps between carrier counts (a rise: 3 to 5 by d_crit, no step down; a
  peak at 4: each side by half of d_crit). Against imported
  real runs, the squared d between the candidate's group and the real one.

Effect sizes rather than p-values: a calibration's candidates run few short
runs (a p-value would say more about their number than about the fit), and
d moves smoothly with the parameters where a verdict jumps. d is clipped to
+-5, so one group with no spread cannot outweigh all the others.
"""

from __future__ import annotations

import math
from collections import defaultdict
from dataclasses import dataclass
from typing import Any

from scipy import stats

from spice.analysis.taxonomy import applies, stepped
from spice.report.reference import Finding, Reference

__all__ = ["Groups", "Loss", "groups_of", "loss_against_reference", "loss_against_runs"]

_D_MAX = 5.0
Key = tuple[str, int]


@dataclass(frozen=True)
class Loss:
    """A candidate's loss, its two parts and every term by name."""

    loss: float
    errors: float | None
    metrics: float | None
    terms: dict[str, float]


@dataclass
class Groups:
    """A campaign's runs by (strategy, carriers): their metric values and error counts."""

    values: dict[Key, dict[str, list[float]]]
    counts: dict[Key, dict[str, int]]
    exposure_s: dict[Key, float]
    """Seconds of the runs whose errors were counted, per group."""


def groups_of(report: dict[str, Any]) -> Groups:
    """The runs of a report dict (`spice.report.build_report`) by strategy and carriers."""
    constant = report["campaign"]["constant"]
    values: dict[Key, dict[str, list[float]]] = defaultdict(lambda: defaultdict(list))
    counts: dict[Key, dict[str, int]] = defaultdict(lambda: defaultdict(int))
    exposure: dict[Key, float] = defaultdict(float)
    for run in report["runs"]:
        levels = run["levels"]
        key = (
            str(levels.get("strategy", constant.get("strategy"))),
            int(levels.get("carriers", constant.get("carriers"))),
        )
        for name, value in run["metrics"].items():
            if isinstance(value, int | float) and math.isfinite(value):
                values[key][name].append(float(value))
        if run["errors_by_category"] is not None:
            for category, n in run["errors_by_category"].items():
                counts[key][category] += n
            exposure[key] += run["window_s"][1] - run["window_s"][0]
    return Groups(dict(values), dict(counts), dict(exposure))


def loss_against_reference(
    groups: Groups,
    ref: Reference,
    metrics: tuple[str, ...],
    errors: tuple[str, ...],
    weights: dict[str, float],
) -> Loss:
    """The loss of a candidate's campaign against a reference's tables and findings."""
    terms: dict[str, float] = {}
    exposure = ref.runs_per_group * ref.duration_s
    error_terms: list[float] = []
    for table in ref.errors:
        for category, row in table.counts.items():
            if category not in errors:
                continue
            for strategy, n in zip(table.strategies, row, strict=True):
                key = (strategy, table.carriers)
                if n is None or not _applies(category, strategy) or not groups.exposure_s.get(key):
                    continue
                mine = groups.counts[key].get(category, 0) * exposure / groups.exposure_s[key]
                term = (math.log1p(mine) - math.log1p(n)) ** 2
                terms[f"errors {table.table} {strategy} {category}"] = term
                error_terms.append(term)
    d_crit = _d_crit(ref.runs_per_group, ref.alpha)
    metric_terms: list[float] = []
    for finding in ref.findings:
        if finding.metric not in metrics:
            continue
        cost = _finding_term(finding, groups, d_crit)
        if cost is not None:
            terms[f"finding {finding.id}"] = cost
            metric_terms.append(cost)
    return _total(error_terms, metric_terms, terms, weights)


def loss_against_runs(
    groups: Groups,
    real: Groups,
    metrics: tuple[str, ...],
    errors: tuple[str, ...],
    weights: dict[str, float],
) -> Loss:
    """The loss of a candidate's campaign against imported real runs, group by group."""
    terms: dict[str, float] = {}
    error_terms: list[float] = []
    metric_terms: list[float] = []
    for key in sorted(real.values.keys() | real.exposure_s.keys()):
        strategy, carriers = key
        label = f"{strategy} c{carriers}"
        if real.exposure_s.get(key) and groups.exposure_s.get(key):
            scale = real.exposure_s[key] / groups.exposure_s[key]
            for category in errors:
                if not _applies(category, strategy):
                    continue
                mine = groups.counts[key].get(category, 0) * scale
                theirs = real.counts[key].get(category, 0)
                term = (math.log1p(mine) - math.log1p(theirs)) ** 2
                terms[f"errors {label} {category}"] = term
                error_terms.append(term)
        for metric in metrics:
            a = groups.values.get(key, {}).get(metric, [])
            b = real.values.get(key, {}).get(metric, [])
            if a and b:
                term = _d(a, b) ** 2
                terms[f"{metric} {label}"] = term
                metric_terms.append(term)
    return _total(error_terms, metric_terms, terms, weights)


def _total(
    error_terms: list[float],
    metric_terms: list[float],
    terms: dict[str, float],
    weights: dict[str, float],
) -> Loss:
    errors = sum(error_terms) / len(error_terms) if error_terms else None
    metrics = sum(metric_terms) / len(metric_terms) if metric_terms else None
    if errors is None and metrics is None:
        raise ValueError("no term of the target could be computed: its groups have no runs")
    loss = weights["errors"] * (errors or 0.0) + weights["metrics"] * (metrics or 0.0)
    return Loss(loss, errors, metrics, terms)


def _applies(category: str, strategy: str) -> bool:
    kind = stepped(strategy)
    return kind is None or applies(category, kind)


def _d_crit(n: int, alpha: float) -> float:
    """The smallest Cohen's d a two-sided t-test of two groups of n finds significant."""
    return float(stats.t.ppf(1 - alpha / 2, 2 * n - 2) * math.sqrt(2 / n))


def _d(a: list[float], b: list[float]) -> float:
    """Cohen's d of a against b (pooled standard deviation), clipped to +-5."""
    mean_a, mean_b = sum(a) / len(a), sum(b) / len(b)
    ss = sum((x - mean_a) ** 2 for x in a) + sum((x - mean_b) ** 2 for x in b)
    dof = len(a) + len(b) - 2
    sd = math.sqrt(ss / dof) if dof > 0 else 0.0
    if sd == 0.0:
        return 0.0 if mean_a == mean_b else math.copysign(_D_MAX, mean_a - mean_b)
    return max(-_D_MAX, min(_D_MAX, (mean_a - mean_b) / sd))


def _hinge(x: float) -> float:
    return max(0.0, x) ** 2


def _finding_term(f: Finding, groups: Groups, d_crit: float) -> float | None:
    """The cost of a finding (None when the campaign lacks its groups)."""

    def at(strategy: str | None, carriers: int | None) -> list[float]:
        return groups.values.get((str(strategy), int(carriers or 0)), {}).get(f.metric, [])

    if f.kind == "pair":
        a, b = at(f.a, f.carriers), at(f.b, f.carriers)
        if not a or not b:
            return None
        d = _d(a, b)
        return {
            "higher": _hinge(d_crit - d),
            "lower": _hinge(d_crit + d),
            "differs": _hinge(d_crit - abs(d)),
            "none": _hinge(abs(d) - d_crit),
        }[f.direction]
    three, four, five = (at(f.strategy, c) for c in (3, 4, 5))
    if not (three and four and five):
        return None
    up, down = _d(four, three), _d(five, four)  # the steps 3 -> 4 and 4 -> 5
    span = _d(five, three)
    shape = {
        "rises": _hinge(d_crit - span) + _hinge(-up) + _hinge(-down),
        "falls": _hinge(d_crit + span) + _hinge(up) + _hinge(down),
        # A peak's two sides need not each be significant, only the omnibus test.
        "peaks at 4": _hinge(d_crit / 2 - up) + _hinge(d_crit / 2 + down),
        "dips at 4": _hinge(d_crit / 2 + up) + _hinge(d_crit / 2 - down),
        "changes": _hinge(d_crit - max(abs(up), abs(down), abs(span))),
        "none": _hinge(max(abs(up), abs(down), abs(span)) - d_crit),
    }
    return shape[f.direction]
