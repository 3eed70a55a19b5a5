"""Replication: each of a reference's findings set beside the campaign's numbers, with a verdict.

A finding is one claim of the report (`spice.report.reference`). SPICE's side
is the comparison the report already computed for the same groups (a record
of `metrics[].pairs` or `.omnibus`), so every number in the replication is
one of the report's own: the test that applied, its p, the Holm-adjusted p,
the group medians and means. The verdict, at the reference's alpha:

- `matched`: both significant the same way (the same direction of a pair, the
  same shape across carrier counts; any way, where the report states none),
  or both not significant;
- `not matched`, and how: the opposite direction (or another shape), significant
  where the report found no difference, or not significant where it found one;
- `not comparable`, and why: the campaign lacks a strategy or carrier count,
  varies other factors too, or SPICE's test is not computable (n/a).

The verdict uses the unadjusted p, as the report's p-values are unadjusted;
the Holm-adjusted one is given beside it. Tables 5.1-5.3 are set beside the
campaign's error tables, SPICE's counts scaled to the report's exposure
(its runs per group times its run length) as the campaign's may differ.
"""

from __future__ import annotations

from typing import Any

from spice.report.reference import Finding, Reference

__all__ = ["FACTOR_TWO_FROM", "RULE", "judge", "replicate"]

#: Cells of tables 5.1-5.3 with at least this count are flagged when SPICE's is not within
#: a factor of two of it; fewer are too few to tell a rate by.
FACTOR_TWO_FROM = 5
RULE = (
    "A finding is matched when SPICE's test agrees with the report's at alpha {alpha:g}: both "
    "significant the same way (the same direction of a pair, or the same shape across the "
    "carrier counts; any significant difference where the report states no direction), or "
    "both not significant. The verdict uses SPICE's unadjusted p of the test whose "
    "assumptions hold, as the report's p-values are unadjusted; the Holm-adjusted p over the "
    "metric's comparisons is given beside it."
)
_FLIP = {"higher": "lower", "lower": "higher"}


def judge(report: str, spice: str) -> tuple[str, str]:
    """(verdict, how) of a finding whose direction is `report`, where SPICE's is `spice`.

    Directions are those of report.json: `none` when not significant, else
    `higher`/`lower` (a pair, a against b) or a trend (`rises`, `peaks at 4`, ...).
    """
    if report == "none":
        if spice == "none":
            return "matched", "both not significant"
        return "not matched", "significant where the report found no difference"
    if spice == "none":
        return "not matched", "not significant where the report found a difference"
    if report in ("differs", "changes"):
        return "matched", "both significant (the report states no direction)"
    if spice == report:
        return "matched", "same direction, both significant"
    if spice == "equal":
        return "not matched", "significant, but with equal medians and means"
    swap = {"higher": "lower", "rises": "falls", "peaks": "dips"}
    swap |= {v: k for k, v in swap.items()}
    turn, _, at = report.partition(" ")
    if spice in (swap.get(report), f"{swap.get(turn)} {at}"):
        return "not matched", f"opposite direction (SPICE: {spice})"
    return "not matched", f"another shape (SPICE: {spice})"


def replicate(ref: Reference, report: dict[str, Any]) -> dict[str, Any]:
    """report.json's `replication` for the report `report` (metrics and errors built)."""
    findings = [_finding(ref, f, report) for f in ref.findings]
    return {
        "reference": {
            "name": ref.name,
            "title": ref.title,
            "file": ref.file,
            "sha256": ref.sha256,
            "alpha": ref.alpha,
            "strategies": list(ref.strategies),
            "carriers": list(ref.carriers),
            "runs_per_group": ref.runs_per_group,
            "duration_s": ref.duration_s,
            "held_out": list(ref.held_out),
        },
        "rule": RULE.format(alpha=ref.alpha),
        "notes": _notes(ref, report),
        "summary": _summary(ref, findings),
        "findings": findings,
        "errors": _errors(ref, report),
    }


def _levels(report: dict[str, Any], name: str) -> list[Any]:
    campaign = report["campaign"]
    for factor in campaign["factors"]:
        if factor["name"] == name:
            return list(factor["levels"])
    return [campaign["constant"][name]] if name in campaign["constant"] else []


def _varies(report: dict[str, Any], name: str) -> bool:
    return any(f["name"] == name for f in report["campaign"]["factors"])


def _why_not(ref: Reference, f: Finding, report: dict[str, Any]) -> str | None:
    """Why the campaign has no comparison of the finding's groups, or None."""
    wanted = [f.a, f.b] if f.kind == "pair" else [f.strategy]
    missing = [s for s in wanted if s not in _levels(report, "strategy")]
    if missing:
        return f"the campaign has no runs of {' or '.join(str(s) for s in missing)}"
    carriers = _levels(report, "carriers")
    needed = [f.carriers] if f.kind == "pair" else list(ref.carriers)
    absent = [c for c in needed if c not in carriers]
    if absent:
        return f"the campaign has no runs with {' or '.join(map(str, absent))} carriers"
    if f.kind == "omnibus" and sorted(carriers) != sorted(ref.carriers):
        counts = ", ".join(map(str, carriers))
        return f"SPICE's test is across carriers {counts}, not the report's"
    factors = [x["name"] for x in report["campaign"]["factors"]]
    others = [name for name in factors if name not in ("strategy", "carriers")]
    if others:
        return f"the runs vary in {', '.join(others)} as well: the report's groups are not defined"
    return None


def _record(f: Finding, report: dict[str, Any], metric: dict[str, Any]) -> dict[str, Any] | None:
    if f.kind == "pair":
        where: dict[str, Any] = {"carriers": f.carriers} if _varies(report, "carriers") else {}
        for r in metric["pairs"]:
            if r["factor"] == "strategy" and {r["a"], r["b"]} == {f.a, f.b} and r["where"] == where:
                return dict(r)
        return None
    where = {"strategy": f.strategy} if _varies(report, "strategy") else {}
    for r in metric["omnibus"]:
        if r["factor"] == "carriers" and r["where"] == where:
            return dict(r)
    return None


def _finding(ref: Reference, f: Finding, report: dict[str, Any]) -> dict[str, Any]:
    metric = next(m for m in report["metrics"] if m["name"] == f.metric)
    out: dict[str, Any] = {"id": f.id, "metric": f.metric, "label": metric["label"]}
    out["kind"] = f.kind
    if f.kind == "pair":
        out.update(carriers=f.carriers, a=f.a, b=f.b)
    else:
        out.update(strategy=f.strategy)
    out.update(claim=f.claim, section=f.section, source=f.source, quote=f.quote, note=f.note)
    out["report"] = {
        "direction": f.direction,
        "directional": f.directional,
        "p": f.p.value,
        "p_below": f.p.below,
        "p_text": f.p.text,
        "test": f.test,
        "table": f.table,
    }
    reason = _why_not(ref, f, report)
    record = None if reason else _record(f, report, metric)
    if reason is None and record is None:
        reason = "SPICE made no comparison of these groups"
    if reason is None and record is not None and record["reason"] is not None:
        reason = f"SPICE's test is not computable (n/a): {record['reason']}"
    if reason is not None or record is None:
        out.update(spice=None, verdict="not comparable", how=reason)
        return out
    # At the reference's alpha, which need not be the report's.
    significant = record["p"] < ref.alpha
    direction = (
        (record["shift"] if f.kind == "pair" else record["trend"]) if significant else "none"
    )
    if f.kind == "pair" and record["a"] != f.a:
        direction = _FLIP.get(direction, direction)  # the record compares b against a
    order = [f.a, f.b] if f.kind == "pair" else record["levels"]
    groups = [_group(report, metric, f, level) for level in order]
    out["spice"] = {
        "groups": groups,
        "test": record["test"],
        "p": record["p"],
        "holm_p": record["holm_p"],
        "holm_family": metric["holm_family"],
        "direction": direction,
    }
    out["verdict"], out["how"] = judge(f.direction, direction)
    return out


def _group(
    report: dict[str, Any], metric: dict[str, Any], f: Finding, level: Any
) -> dict[str, Any]:
    """One group the finding rests on: its levels, n, median and mean."""
    if f.kind == "pair":
        levels = {"strategy": level, "carriers": f.carriers}
    else:
        levels = {"strategy": f.strategy, "carriers": level}
    names = [x["name"] for x in report["campaign"]["factors"]]
    key = {k: v for k, v in levels.items() if k in names}
    g = next(g for g in metric["groups"] if g["levels"] == key)
    box = g["box"] or {}
    return {"levels": levels, "n": g["n"], "median": box.get("median"), "mean": g["mean"]}


def _tally(findings: list[dict[str, Any]]) -> dict[str, int]:
    directional = [f for f in findings if f["report"]["directional"]]
    return {
        "findings": len(findings),
        "matched": sum(f["verdict"] == "matched" for f in findings),
        "not_matched": sum(f["verdict"] == "not matched" for f in findings),
        "not_comparable": sum(f["verdict"] == "not comparable" for f in findings),
        "directional": len(directional),
        "directional_matched": sum(f["verdict"] == "matched" for f in directional),
        "directional_comparable": sum(f["verdict"] != "not comparable" for f in directional),
    }


def _summary(ref: Reference, findings: list[dict[str, Any]]) -> dict[str, Any]:
    metrics = list(dict.fromkeys(f["metric"] for f in findings))
    return {
        "all": _tally(findings),
        "held_out": _tally([f for f in findings if f["metric"] in ref.held_out]),
        "by_metric": {m: _tally([f for f in findings if f["metric"] == m]) for m in metrics},
    }


def _notes(ref: Reference, report: dict[str, Any]) -> list[str]:
    """Where the campaign's protocol is not the report's: what that means for the verdicts."""
    notes = []
    sizes = report["protocol"]["runs_per_group"]
    if sizes["max"] < ref.runs_per_group:
        size = f"{sizes['min']}" + (f"-{sizes['max']}" if sizes["max"] != sizes["min"] else "")
        notes.append(
            f"SPICE's groups have {size} runs, the report's "
            f"{ref.runs_per_group}: its tests have less power, so 'not significant' says less."
        )
    window = report["campaign"]["window"]["length_s"]
    if window["max"] < ref.duration_s:
        notes.append(
            f"SPICE's metrics windows are {window['min']:.0f}-{window['max']:.0f} s long, the "
            f"report's runs {ref.duration_s:g} s: error counts are scaled to the report's "
            f"{ref.runs_per_group} runs x {ref.duration_s:g} s."
        )
    return notes


def _errors(ref: Reference, report: dict[str, Any]) -> dict[str, Any]:
    exposure = ref.runs_per_group * ref.duration_s
    tables: list[dict[str, Any]] = []
    for table in ref.errors:
        where = {"carriers": table.carriers} if _varies(report, "carriers") else {}
        same = table.carriers in _levels(report, "carriers")
        mine = [
            t
            for t in report["errors"]["tables"]
            if same and t["where"] == where and t["factor"] == "strategy"
        ]
        columns = {c["level"]: c for c in (mine[0]["columns"] if mine else [])}
        rows = []
        for category, counts in table.counts.items():
            cells = [
                _cell(s, n, columns.get(s), category, exposure)
                for s, n in zip(table.strategies, counts, strict=True)
            ]
            for c in cells:
                c["why"] = (
                    ref.why(category, c["strategy"], table.carriers) if c["flagged"] else None
                )
            rows.append({"category": category, "cells": cells})
        tables.append({"table": table.table, "carriers": table.carriers, "rows": rows})
    cells = [c for t in tables for r in t["rows"] for c in r["cells"]]
    big = [c for c in cells if isinstance(c["report"], int) and c["report"] >= FACTOR_TWO_FROM]
    return {
        "exposure_s": exposure,
        "factor_two_from": FACTOR_TWO_FROM,
        "tables": tables,
        "summary": {
            "cells": len(cells),
            "compared": sum(c["spice"] is not None for c in cells),
            "report_5_or_more": len(big),
            "flagged": sum(c["flagged"] for c in big),
            "flagged_explained": sum(c["flagged"] and c["why"] is not None for c in big),
            "within_factor_two": sum(c["ratio"] is not None and not c["flagged"] for c in big),
        },
    }


def _cell(
    strategy: str, n: int | None, column: dict[str, Any] | None, category: str, exposure: float
) -> dict[str, Any]:
    counted = column is not None and column["counted"] > 0 and column["counted_s"] > 0
    count = column["counts"][category] if counted and column is not None else None
    scaled = None
    if count is not None and column is not None:
        scaled = count * exposure / column["counted_s"]
    ratio = scaled / n if scaled is not None and n else None
    big = n is not None and n >= FACTOR_TWO_FROM
    flagged = big and ratio is not None and not 0.5 <= ratio <= 2.0
    return {
        "strategy": strategy,
        "report": "-" if n is None else n,
        "spice": count,
        "spice_applies": None if column is None else category not in column["not_applicable"],
        "spice_scaled": scaled,
        "ratio": ratio,
        "flagged": flagged,
    }
