"""The replication section's blocks, drawn from report.json's `replication`.

A summary of the verdicts (all findings, each metric, the held-out metrics),
one table per metric with every finding beside SPICE's numbers and its
verdict, and tables 5.1-5.3 beside SPICE's error counts.
"""

from __future__ import annotations

from typing import Any

from spice.report.document_blocks import Block, Heading, Paragraph, Table, fmt_num, fmt_p

__all__ = ["replication_blocks"]

#: The reference's test names as the report writes them.
_TESTS = {
    "t-test": "t-test",
    "mann-whitney": "Mann-Whitney",
    "anova": "ANOVA",
    "kruskal-wallis": "Kruskal-Wallis",
}


def replication_blocks(report: dict[str, Any]) -> list[Block]:
    """The section, or nothing when the report was made without `--compare-with`."""
    rep = report.get("replication")
    if rep is None:
        return []
    ref = rep["reference"]
    out: list[Block] = [Heading("Replication of the report's findings", 2)]
    out.append(
        Paragraph(
            f"Reference: {ref['title']} ({ref['file']}, SHA-256 {ref['sha256'][:12]}), "
            f"{len(rep['findings'])} findings: each claim of its sections 5.2.1 and 5.3 with the "
            f"p-value of its appendix A, set beside the comparison SPICE made of the same groups. "
            f"{rep['rule']}"
        )
    )
    out.extend(Paragraph(n, note=True) for n in rep["notes"])
    labels = {m["name"]: m["label"] for m in report["metrics"]}
    out.append(Paragraph(_summary_text(rep, labels)))
    out.append(_summary_table(report, rep))
    by_metric: dict[str, list[dict[str, Any]]] = {}
    for f in rep["findings"]:
        by_metric.setdefault(f["metric"], []).append(f)
    for k, (_, findings) in enumerate(by_metric.items(), 2):
        out.append(_findings_table(k, findings))
    out.extend(_error_blocks(rep, len(by_metric) + 2))
    return out


def _tally_text(t: dict[str, int]) -> str:
    return (
        f"{t['matched']} of {t['findings']} matched, {t['not_matched']} not matched, "
        f"{t['not_comparable']} not comparable; of the {t['directional']} that state a "
        f"direction, {t['directional_matched']} matched ({t['directional_comparable']} "
        "comparable)"
    )


def _summary_text(rep: dict[str, Any], labels: dict[str, str]) -> str:
    s = rep["summary"]
    held = ", ".join(labels.get(m, m) for m in rep["reference"]["held_out"]) or "none"
    return (
        f"SPICE against the report: {_tally_text(s['all'])}. The findings on the metrics a "
        f"calibration may not be fitted to ({held}): {_tally_text(s['held_out'])}."
    )


def _summary_table(report: dict[str, Any], rep: dict[str, Any]) -> Table:
    labels = {m["name"]: m["label"] for m in report["metrics"]}
    s = rep["summary"]
    rows = [[labels.get(m, m), *_tally_row(t)] for m, t in s["by_metric"].items()]
    held = ", ".join(labels.get(m, m) for m in rep["reference"]["held_out"])
    rows.append([f"held out ({held})", *_tally_row(s["held_out"])])
    rows.append(["all findings", *_tally_row(s["all"])])
    header = [
        [
            "findings on",
            "findings",
            "matched",
            "not matched",
            "not comparable",
            "directional: matched / comparable / all",
        ]
    ]
    return Table("Table R.1: verdicts", header, rows)


def _tally_row(t: dict[str, int]) -> list[str]:
    directional = f"{t['directional_matched']} / {t['directional_comparable']} / {t['directional']}"
    counts = [t["findings"], t["matched"], t["not_matched"], t["not_comparable"]]
    return [*map(str, counts), directional]


def _direction(f: dict[str, Any], direction: str) -> str:
    """A direction in words, for the finding's groups."""
    if direction == "none":
        return "no significant difference" if f["kind"] == "pair" else "no significant change"
    if f["kind"] == "pair":
        if direction in ("higher", "lower"):
            return f"{f['a']} {direction} than {f['b']}"
        return "differ (no direction stated)" if direction == "differs" else direction
    if direction == "changes":
        return "changes (no shape stated)"
    if direction.startswith(("peaks", "dips")):
        return f"{direction} carriers"
    return f"{direction} with more carriers"


def _findings_table(k: int, findings: list[dict[str, Any]]) -> Table:
    rows = []
    for f in findings:
        at = f"{f['carriers']} carriers" if f["kind"] == "pair" else f"{f['strategy']}"
        r = f["report"]
        quoted = f"; the text: {f['quote']}" if f["quote"] else ""
        report = (
            f"{_direction(f, r['direction'])}; {_TESTS[r['test']]} p {r['p_text']}{quoted} "
            f"({f['section']}; {f['source']})"
        )
        spice = "n/a"
        if f["spice"] is not None:
            sp = f["spice"]
            groups = "; ".join(
                f"{_group_name(f, g)}: median {fmt_num(g['median'])}, mean {fmt_num(g['mean'])} "
                f"(n {g['n']})"
                for g in sp["groups"]
            )
            spice = (
                f"{_direction(f, sp['direction'])}; {groups}; {sp['test']} p {fmt_p(sp['p'])} "
                f"(Holm-adjusted over {sp['holm_family']}: {fmt_p(sp['holm_p'])})"
            )
        verdict = f"{f['verdict']}: {f['how']}"
        note = f" Note: {f['note']}" if f["note"] else ""
        rows.append([f"{f['id']}: {f['claim']}{note}", at, report, spice, verdict])
    header = [["finding", "at", "the report", "SPICE (unadjusted p, Holm beside)", "verdict"]]
    label = findings[0]["label"]
    return Table(f"Table R.{k}: findings on {label}", header, rows, numeric_from=99)


def _group_name(f: dict[str, Any], g: dict[str, Any]) -> str:
    levels = g["levels"]
    return str(levels["strategy"]) if f["kind"] == "pair" else f"{levels['carriers']} carriers"


def _error_blocks(rep: dict[str, Any], first: int) -> list[Block]:
    e = rep["errors"]
    ref = rep["reference"]
    s = e["summary"]
    out: list[Block] = [
        Paragraph(
            "Tables 5.1-5.3 beside SPICE's error counts: per cell the report's count, SPICE's "
            f"per the report's {ref['runs_per_group']} runs x {ref['duration_s']:g} s "
            f"({e['exposure_s']:g} s of runs; the raw count in brackets where the campaign's "
            "exposure differs) and their ratio, SPICE / report. '-' is a category that does not "
            "apply. Of the report's cells with "
            f"{e['factor_two_from']} or more, SPICE is within a factor of two in "
            f"{s['within_factor_two']} and not in {s['flagged']} (marked !, each listed "
            f"under its table with why, where that is known: {s.get('flagged_explained', 0)} "
            "of them), of "
            f"{s['report_5_or_more']}; {s['compared']} of {s['cells']} cells have a SPICE count."
        )
    ]
    for k, t in enumerate(e["tables"], first):
        strategies = [c["strategy"] for c in t["rows"][0]["cells"]]
        header = [
            ["", *(x for s_ in strategies for x in (s_, "", ""))],
            ["error category", *(["report", "SPICE", "ratio"] * len(strategies))],
        ]
        spans = [(0, 1 + 3 * i, 3 + 3 * i) for i in range(len(strategies))]
        rows = [[r["category"], *(x for c in r["cells"] for x in _cell(c))] for r in t["rows"]]
        title = f"Table R.{k}: table {t['table']} ({t['carriers']} carriers) beside SPICE's"
        out.append(Table(title, header, rows, "! : not within a factor of two.", 1, spans))
        misses = [
            f"! {c['strategy']}, {r['category']}: {c['why'] or 'not explained.'}"
            for r in t["rows"]
            for c in r["cells"]
            if c["flagged"] and isinstance(c["report"], int) and c["report"] >= e["factor_two_from"]
        ]
        out.extend(Paragraph(text) for text in misses)
    return out


def _cell(c: dict[str, Any]) -> list[str]:
    report = str(c["report"])
    if c["spice"] is None:
        return [report, "n/a", "n/a"]
    scaled = c["spice_scaled"]
    spice = f"{scaled:.3g}" if abs(scaled - c["spice"]) < 1e-9 else f"{scaled:.3g} ({c['spice']})"
    if c["spice_applies"] is False:
        spice = f"- ({c['spice']})" if c["spice"] else "-"
    ratio = "n/a" if c["ratio"] is None else f"{c['ratio']:.2f}" + (" !" if c["flagged"] else "")
    return [report, spice, ratio]
