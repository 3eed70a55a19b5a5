"""The report as a list of blocks (headings, paragraphs, figures, tables) built from its JSON.

Both renderers (`document_html`, `document_pdf`) draw these blocks, so the
HTML and the PDF hold the same text and numbers, and every number in them is
one of report.json's, formatted here once.
"""

from __future__ import annotations

from typing import Any

from spice.report.document_blocks import (
    Block,
    Figure,
    Heading,
    Paragraph,
    Table,
    fmt_num,
    fmt_p,
)
from spice.report.document_counterfactuals import counterfactual_blocks
from spice.report.document_figures import boxplot_png
from spice.report.document_heat import heat_blocks
from spice.report.document_model_protocol import protocol_blocks
from spice.report.document_model_replication import replication_blocks
from spice.report.document_stats import where_text

__all__ = ["Block", "Figure", "Heading", "Paragraph", "Table", "blocks", "error_cell", "fmt_p"]


def _num(x: float | None, digits: int = 3) -> str:
    return fmt_num(x, digits)


def _with_ci(value: float | None, ci: list[float] | None) -> str:
    """An effect size and its CI where it has one (older report.json files have none)."""
    if value is None or value != value:  # None or nan
        return "n/a"
    return f"{value:.2f}" if ci is None else f"{value:.2f} [{ci[0]:.2f}, {ci[1]:.2f}]"


def _effect(e: dict[str, float | None] | None) -> str:
    if e is None or None in e.values():
        return "n/a"
    return f"{e['value']:.2f} [{e['low']:.2f}, {e['high']:.2f}]"


def blocks(report: dict[str, Any]) -> list[Block]:
    """Every block of the report, in reading order."""
    out: list[Block] = [Heading("SPICE campaign report", 1), *_header(report)]
    out.extend(protocol_blocks(report))
    factors = report["campaign"]["factors"]
    for i, metric in enumerate(report["metrics"], 1):
        out.extend(_metric(i, metric, factors))
    out.extend(_errors(report))
    out.extend(heat_blocks(report, len(report["metrics"]) + 1))
    out.extend(replication_blocks(report))
    out.extend(counterfactual_blocks(report))
    out.extend(_appendix(report))
    return out


def _header(report: dict[str, Any]) -> list[Block]:
    c = report["campaign"]
    window = c["window"]
    length = window["length_s"]
    span = (
        f"{length['min']:.1f} s"
        if length["min"] == length["max"]
        else f"{length['min']:.1f} to {length['max']:.1f} s"
    )
    last = "the whole run" if window["last_s"] is None else f"the last {window['last_s']:g} s"
    rows = [["source", f"{report['source']['path']} ({report['source']['kind']})"]]
    rows.append(["runs", str(c["runs"])])
    for f in c["factors"]:
        kind = "compared across levels" if f["numeric"] else "compared pairwise"
        levels = ", ".join(str(v) for v in f["levels"])
        rows.append([f"factor {f['name']}", f"{levels} ({kind})"])
    for name, why in c["dropped"].items():
        rows.append([f"not a factor: {name}", f"its level follows from {why}"])
    for name, value in c["constant"].items():
        rows.append([name, str(value)])
    rows.append(["configured duration", ", ".join(f"{d:g} s" for d in c["durations_s"])])
    rows.append(["metrics window", f"{last} of each run: {span}"])
    rows.append(["significance level", f"{report['alpha']:g}"])
    intro = (
        "Per metric: box plots (Tukey hinges, outliers beyond 1.5 x IQR, runs per box), "
        "Shapiro-Wilk per group and Bartlett across groups, pairwise comparisons (Student t "
        "and Mann-Whitney U; * marks the test whose assumptions fail; the U test is exact "
        "when neither sample has 50 values or more and there are no ties, else the normal "
        "approximation with tie and continuity correction, as R's wilcox.test, and each "
        "comparison names the one it used), comparisons across levels (one-way ANOVA and "
        "Kruskal-Wallis, marked the same way, with the direction of a significant one: "
        "rises, falls, peaks or dips), effect sizes with 95% confidence intervals (Cohen's d "
        "by its normal approximation, rank-biserial r by Newcombe's score interval, which "
        "stays informative when the samples are fully separated), Holm-adjusted p-values "
        "over the comparisons of the metric, and Tukey HSD or Dunn's test after a "
        "significant omnibus test. Then the errors per category (report 5.2.2)."
    )
    return [Table("Campaign", [["", ""]], rows, numeric_from=99), Paragraph(intro)]


def _metric(i: int, m: dict[str, Any], factors: list[dict[str, Any]]) -> list[Block]:
    unit = f" ({m['unit']})" if m["unit"] else ""
    out: list[Block] = [Heading(f"{i}. {m['label'].capitalize()}{unit}", 2)]
    out.append(Figure(boxplot_png(m, factors), f"Figure {i}: {m['label']} ({m['name']})."))
    out.append(Paragraph(m["finding"]))
    out.extend(Paragraph(n, note=True) for n in m["notes"])
    names = [f["name"] for f in factors]
    rows = []
    for g in m["groups"]:
        box = g["box"] or {}
        rows.append(
            [str(g["levels"][n]) for n in names]
            + [
                str(g["n"]),
                _num(box.get("median")),
                _num(g["mean"]),
                str(len(box.get("outliers", []))),
                fmt_p(g["shapiro_p"]),
            ]
        )
    header = [[*names, "n", "median", "mean", "outliers", "Shapiro-Wilk p"]]
    note = f"Bartlett across all groups: p {fmt_p(m['bartlett_p'])}."
    out.append(Table(f"Table {i}.1: groups of {m['label']}", header, rows, note, len(names)))
    if m["pairs"]:
        out.append(_pairs(i, m))
    if m["omnibus"]:
        out.append(_omnibus(i, m))
    return out


def _pairs(i: int, m: dict[str, Any]) -> Table:
    rows, skipped = [], []
    for r in m["pairs"]:
        head = [
            where_text(r["where"]) or "all",
            f"{r['a']} vs {r['b']}",
            "/".join(map(str, r["n"])),
        ]
        if r["reason"] is not None:
            rows.append([*head, *(["n/a"] * 7)])
            skipped.append(f"{head[0]}, {head[1]}: not computable, {r['reason']}.")
            continue
        t, u = r["t"], r["mann_whitney"]
        rows.append(
            [
                *head,
                fmt_p(t["p"], r["marks"]["t"]),
                fmt_p(u["p"], r["marks"]["mann_whitney"]),
                fmt_p(r["assumptions"]["bartlett_p"]),
                r["test"],
                fmt_p(r["holm_p"]),
                _effect(r["effects"]["cohen_d"]),
                _effect(r["effects"]["rank_biserial"]),
            ]
        )
    header = [
        ["at", "pair", "n", "t-test p", "Mann-Whitney p", "Bartlett p", "test used", "Holm p",
         "Cohen's d [95% CI]", "rank-biserial r [95% CI]"]
    ]  # fmt: skip
    note = (
        "* marks the t-test where its assumptions (Shapiro-Wilk for both groups, Bartlett) "
        "fail; Holm's adjustment is over the applying tests of this metric "
        f"({m['holm_family']} tests). {' '.join(skipped)}"
    ).strip()
    return Table(f"Table {i}.2: pairwise comparisons of {m['label']}", header, rows, note, 2)


def _omnibus(i: int, m: dict[str, Any]) -> Table:
    rows, skipped = [], []
    for r in m["omnibus"]:
        head = [
            where_text(r["where"]) or "all",
            f"{r['factor']} {', '.join(map(str, r['levels']))}",
            "/".join(map(str, r["n"])),
        ]
        if r["reason"] is not None:
            rows.append([*head, *(["n/a"] * 8)])
            skipped.append(f"{head[0]}, {head[1]}: not computable, {r['reason']}.")
            continue
        post = (
            "; ".join(f"{h['a']} vs {h['b']}: {fmt_p(h['p'])}" for h in r["posthoc"])
            or "not run (omnibus not significant)"
        )
        method = {"tukey-hsd": "Tukey HSD", "dunn-holm": "Dunn (Holm)"}
        if r["posthoc"]:
            post = f"{method.get(r['posthoc'][0]['method'], '')}: {post}"
        rows.append(
            [
                *head,
                fmt_p(r["anova"]["p"], r["marks"]["anova"]),
                fmt_p(r["kruskal"]["p"], r["marks"]["kruskal"]),
                fmt_p(r["assumptions"]["bartlett_p"]),
                fmt_p(r["holm_p"]),
                r["direction"],
                _with_ci(r["effects"]["eta_squared"], r["effects"].get("eta_squared_ci")),
                _with_ci(r["effects"]["epsilon_squared"], r["effects"].get("epsilon_squared_ci")),
                post,
            ]
        )
    header = [
        ["within", "across", "n", "ANOVA p", "Kruskal-Wallis p", "Bartlett p", "Holm p",
         "direction", "eta^2 [95% CI]", "epsilon^2 [95% CI]", "post hoc (adjusted p)"]
    ]  # fmt: skip
    note = " ".join(
        [
            "* marks ANOVA where its assumptions fail, as in table A.4. The direction is the "
            "shape of the group medians over the levels where the applying test is "
            "significant (none where it is not). The CI of eta^2 is from the noncentral F, "
            "that of epsilon^2 a seeded BCa bootstrap.",
            *skipped,
        ]
    )
    return Table(f"Table {i}.3: across levels, {m['label']}", header, rows, note, 2)


def _errors(report: dict[str, Any]) -> list[Block]:
    e = report["errors"]
    out: list[Block] = [Heading("Errors by category (report 5.2.2)", 2)]
    out.append(
        Paragraph(
            "Counts summed over the runs of each group, in each run's metrics window, "
            "by the rules of spice.analysis.taxonomy (as spice metrics prints them). "
            "'-' marks a category that does not apply to the strategy, as in the report's "
            "tables 5.1-5.3: straight-line planner, stuck in workstation, deadlock (no "
            "collision) and unable to move for a stepped planner (STAP), small collision for a "
            "path planner (FPSP). Elsewhere a zero is a zero."
        )
    )
    out.extend(Paragraph(n, note=True) for n in e["notes"])
    for j, t in enumerate(e["tables"], 1):
        levels = [str(c["level"]) if t["factor"] else "all runs" for c in t["columns"]]
        rows = [[cat, *(error_cell(c, cat) for c in t["columns"])] for cat in e["categories"]]
        rows.append(["runs counted", *(f"{c['counted']} of {c['runs']}" for c in t["columns"])])
        title = f"Table E.{j}: errors" + (f" for {where_text(t['where'])}" if t["where"] else "")
        counted = [
            f"{c['counts'][cat]} {cat} for {c['level']}"
            for c in t["columns"]
            for cat in c.get("not_applicable", [])
            if c["counts"][cat]
        ]
        note = (
            "'- (n)': SPICE counted n in a category that does not apply to the strategy ("
            + "; ".join(counted)
            + ")."
            if counted
            else ""
        )
        out.append(Table(title, [["error category", *levels]], rows, note))
    return out


def error_cell(column: dict[str, Any], category: str) -> str:
    """A cell of an error table: the count, '-' where the category does not apply, and
    '- (n)' where it does not but SPICE counted some (shown, never dropped)."""
    n = column["counts"][category]
    if category not in column.get("not_applicable", []):
        return str(n)
    return f"- ({n})" if n else "-"


def _appendix(report: dict[str, Any]) -> list[Block]:
    """Tables as the report's A.1-A.4: rows are metrics, columns the strata."""
    out: list[Block] = []
    pairs: dict[tuple[str, str, str], list[tuple[str, dict[str, Any]]]] = {}
    omni: dict[str, list[tuple[str, dict[str, Any]]]] = {}
    for m in report["metrics"]:
        for r in m["pairs"]:
            key = (r["factor"], str(r["a"]), str(r["b"]))
            pairs.setdefault(key, []).append((m["label"], r))
        for r in m["omnibus"]:
            omni.setdefault(r["factor"], []).append((m["label"], r))
    if pairs or omni:
        out.append(Heading("Appendix: p-values as in the report's tables A.1-A.4", 2))
    for k, ((factor, a, b), items) in enumerate(pairs.items(), 1):
        out.append(_wide(f"Table A.{k}: {factor} {a} vs {b}", items, ("t", "mann_whitney"),
                         ("t-test", "Mann-Whitney")))  # fmt: skip
    for k, (factor, items) in enumerate(omni.items(), len(pairs) + 1):
        out.append(_wide(f"Table A.{k}: across {factor}", items, ("anova", "kruskal"),
                         ("ANOVA", "Kruskal-Wallis")))  # fmt: skip
    return out


def _wide(
    title: str, items: list[tuple[str, dict[str, Any]]], tests: tuple[str, str],
    names: tuple[str, str],
) -> Table:  # fmt: skip
    strata = list(dict.fromkeys(where_text(r["where"]) or "all" for _, r in items))
    by_metric: dict[str, dict[str, dict[str, Any]]] = {}
    for label, r in items:
        by_metric.setdefault(label, {})[where_text(r["where"]) or "all"] = r
    rows = []
    for label, cells in by_metric.items():
        row = [label]
        for test in tests:
            for s in strata:
                cell = cells.get(s)
                if cell is None or cell["reason"] is not None:
                    row.append("n/a")
                else:
                    row.append(fmt_p(cell[test]["p"], cell["marks"][test]))
        rows.append(row)
    header = [
        ["", *([names[0]] * len(strata)), *([names[1]] * len(strata))],
        ["metric", *strata, *strata],
    ]
    spans = [(0, 1, len(strata)), (0, len(strata) + 1, 2 * len(strata))]
    note = "* marks the p-value of the test whose assumptions fail."
    return Table(title, header, rows, note, 1, spans)
