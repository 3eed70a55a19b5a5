"""The report's congestion section: its numbers are the views', its figure is in both files."""

from __future__ import annotations

import json
from collections import defaultdict
from pathlib import Path
from typing import Any

from spice.analysis.database import connect_for_queries
from tests.report.test_report_render import pdf_text


def test_heat_panels_are_the_mean_waiting_per_run_of_each_group(
    campaign: Path, report_dir: Path
) -> None:
    report: dict[str, Any] = json.loads((report_dir / "report.json").read_text())
    heat = report["heat"]
    assert heat["quantity"] == "waiting" and heat["cell_m"] == 0.25 and heat["note"] is None
    panels = {(p["strategy"], p["carriers"]): p for p in heat["panels"]}
    assert sorted(panels) == [("fpsp-sq", 3), ("fpsp-sq", 5), ("stap", 3), ("stap", 5)]
    con = connect_for_queries(campaign / "runs.duckdb")
    try:
        rows = con.execute(
            "SELECT r.strategy, r.carriers, h.ix, h.iy, h.waiting_ns "
            "FROM heat_cells_over(?) AS h JOIN runs AS r USING (run_id)",
            [report["campaign"]["window"]["last_s"]],
        ).fetchall()
    finally:
        con.close()
    sums: dict[tuple[str, int], dict[tuple[int, int], int]] = defaultdict(dict)
    for strategy, carriers, ix, iy, ns in rows:
        cell = sums[(strategy, carriers)]
        cell[(ix, iy)] = cell.get((ix, iy), 0) + ns
    runs = defaultdict(int)
    for run in report["runs"]:
        runs[(run["levels"]["strategy"], run["levels"]["carriers"])] += 1
    for key, panel in panels.items():
        assert panel["runs"] == runs[key] == 3
        expected = {c: ns / (3 * 1e9) for c, ns in sums[key].items() if ns}
        assert {(ix, iy): v for ix, iy, v in panel["cells"]} == expected
        assert expected, "every group's carriers wait somewhere"


def test_the_section_and_its_figure_are_in_the_html_and_the_pdf(report_dir: Path) -> None:
    report: dict[str, Any] = json.loads((report_dir / "report.json").read_text())
    number = len(report["metrics"]) + 1
    caption = f"Figure {number}: time waiting per floor cell, by strategy and carrier count."
    html = (report_dir / "report.html").read_text(encoding="utf-8")
    section = html[html.index("<h2>Congestion on the floor</h2>") :]
    assert section.index("coloured by the seconds carriers stood still") < section.index(
        '<img src="data:image/png;base64,'
    )
    assert f"<figcaption>{caption}</figcaption>" in section
    text = pdf_text((report_dir / "report.pdf").read_bytes())
    assert "Congestion on the floor" in text
    assert caption in text
