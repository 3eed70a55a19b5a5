"""Tables 5.1-5.3 of SPICE's report: '-' where a category does not apply, as the report has.

Which categories apply follows from the registry (is the strategy's plan
stepped?), never from its name; a count in a category that does not apply is
shown beside the '-', not dropped.
"""

from __future__ import annotations

import json
import re
from pathlib import Path
from typing import Any

from spice.analysis.taxonomy import CATEGORIES, applies, stepped
from spice.report.document_data import Run
from spice.report.document_errors import not_applicable
from spice.report.document_model import Table, blocks, error_cell


def run(strategy: str | None) -> Run:
    return Run("r", "/nope.mcap", "", {}, {}, (0, 1), None, strategy=strategy)


def test_the_columns_say_which_categories_do_not_apply(report_dir: Path) -> None:
    report: dict[str, Any] = json.loads((report_dir / "report.json").read_text())
    seen = set()
    for table in report["errors"]["tables"]:
        for column in table["columns"]:
            kind = stepped(column["level"])
            assert kind is not None
            want = [c for c in CATEGORIES if not applies(c, kind)]
            assert column["not_applicable"] == want
            assert set(column["counts"]) == set(CATEGORIES)  # every count is kept
            seen.add(kind)
    assert seen == {True, False}  # the fixture has a stepped and a path planner


def test_the_html_has_a_dash_in_each_cell_that_does_not_apply(report_dir: Path) -> None:
    report: dict[str, Any] = json.loads((report_dir / "report.json").read_text())
    html = (report_dir / "report.html").read_text(encoding="utf-8")
    tables = [b for b in blocks(report) if isinstance(b, Table) and "E." in b.title]
    assert len(tables) == len(report["errors"]["tables"])
    for block, table in zip(tables, report["errors"]["tables"], strict=True):
        for row in block.rows[: len(CATEGORIES)]:
            for cell, column in zip(row[1:], table["columns"], strict=True):
                dash = row[0] in column["not_applicable"]
                assert cell.startswith("-") == dash, (row[0], column["level"], cell)
    errors = html.split("<h2>Errors by category", 1)[1].split("<h2>", 1)[0]
    dashes = re.findall(r'<td class="num">-( \(\d+\))?</td>', errors)
    want = sum(len(c["not_applicable"]) for t in report["errors"]["tables"] for c in t["columns"])
    assert len(dashes) == want > 0


def test_a_count_where_a_category_does_not_apply_is_shown_not_dropped() -> None:
    column = {
        "counts": dict.fromkeys(CATEGORIES, 0) | {"small collision": 3, "fatal collision": 2},
        "not_applicable": ["small collision"],
    }
    assert error_cell(column, "small collision") == "- (3)"
    assert error_cell(column, "fatal collision") == "2"
    column["counts"]["small collision"] = 0
    assert error_cell(column, "small collision") == "-"


def test_unknown_or_mixed_strategies_get_no_dash() -> None:
    path = [c for c in CATEGORIES if not applies(c, False)]
    sq, st = "fpsp-sq", "stap"  # any registered pair of a path and a stepped planner
    assert stepped(sq) is False and stepped(st) is True
    assert not_applicable([run(sq), run(sq)]) == path
    assert not_applicable([run(sq), run(st)]) == []  # mixed: every category may apply
    assert not_applicable([run("unknown")]) == []
    assert not_applicable([run(None)]) == []
