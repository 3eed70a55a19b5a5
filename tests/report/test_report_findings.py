"""What report.json says of each comparison: the test used, by name, and which way it went.

The test behind a Mann-Whitney p is named as scipy computed it (`exact`, or
`asymptotic, continuity corrected`), not as the report's "with continuity
correction" for all; an omnibus finding says how the metric changes over the
carrier counts (rises, falls, peaks at 4, ...), read here again from the
database's values.
"""

from __future__ import annotations

import itertools
import json
import re
from html.parser import HTMLParser
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from spice.report.document_model import Table, blocks
from tests.report.test_report_pvalues import runs_from_db

ALPHA = 0.05


@pytest.fixture(scope="module")
def report(report_dir: Path) -> dict[str, Any]:
    loaded: dict[str, Any] = json.loads((report_dir / "report.json").read_text())
    return loaded


class _Text(HTMLParser):
    def __init__(self) -> None:
        super().__init__()
        self.parts: list[str] = []

    def handle_data(self, data: str) -> None:
        self.parts.append(data)


def html_text(report_dir: Path) -> str:
    parser = _Text()
    parser.feed((report_dir / "report.html").read_text(encoding="utf-8"))
    return re.sub(r"\s+", " ", " ".join(parser.parts))


def test_each_pair_names_the_test_it_used(report: dict[str, Any], report_dir: Path) -> None:
    text = html_text(report_dir)
    names = set()
    for metric in report["metrics"]:
        for pair in metric["pairs"]:
            if pair["reason"] is not None:
                continue
            method = pair["mann_whitney"]["method"]
            if pair["applies"] == "t":
                assert pair["test"] == "Student t"
            elif method == "exact":
                assert pair["test"] == "Mann-Whitney U, exact"
            else:
                assert pair["test"] == "Mann-Whitney U, asymptotic, continuity corrected"
            names.add(pair["test"])
    # The fixture's small samples without ties get the exact test; it says so.
    assert "Mann-Whitney U, exact" in names
    for name in names:
        assert name in text
    assert "with continuity correction;" not in text


def shape(values: list[float], means: list[float], levels: list[Any]) -> str:
    """This test's own reading of a trend (strict steps of (median, mean))."""
    keys = list(zip(values, means, strict=True))
    ups = [b > a for a, b in itertools.pairwise(keys)]
    downs = [b < a for a, b in itertools.pairwise(keys)]
    if all(ups):
        return "rises"
    if all(downs):
        return "falls"
    if len(keys) == 3 and ups[0] and downs[1]:
        return f"peaks at {levels[1]}"
    if len(keys) == 3 and downs[0] and ups[1]:
        return f"dips at {levels[1]}"
    return "changes"


def test_omnibus_findings_have_their_direction(report: dict[str, Any], campaign: Path) -> None:
    rows = runs_from_db(campaign / "runs.duckdb")
    directed = 0
    for metric in report["metrics"]:
        for omni in metric["omnibus"]:
            if omni["reason"] is not None:
                continue
            groups = [
                np.asarray(
                    [
                        r[metric["name"]]
                        for r in rows
                        if r["strategy"] == omni["where"]["strategy"]
                        and r["carriers"] == lv
                        and r[metric["name"]] is not None
                    ],
                    dtype=float,
                )
                for lv in omni["levels"]
            ]
            medians = [float(np.median(g)) for g in groups]
            means = [float(g.mean()) for g in groups]
            assert omni["medians"] == pytest.approx(medians)
            assert omni["trend"] == shape(medians, means, omni["levels"])
            significant = omni["p"] < ALPHA
            assert omni["direction"] == (omni["trend"] if significant else "none")
            if significant:
                directed += 1
                verb = {"rises": "rose", "falls": "fell"}.get(omni["trend"], "")
                lead = f"For strategy = {omni['where']['strategy']}, {metric['label']} {verb}"
                assert lead in metric["finding"], metric["finding"]
    assert directed  # the fixture has significant omnibus tests


def test_each_significant_pair_has_its_direction(report: dict[str, Any]) -> None:
    for metric in report["metrics"]:
        for pair in metric["pairs"]:
            if pair["reason"] is not None:
                continue
            if pair["p"] >= ALPHA:
                assert pair["direction"] == "none"
                continue
            a, b = pair["medians"]
            want = "higher" if (a - b or pair["means"][0] - pair["means"][1]) > 0 else "lower"
            assert pair["direction"] == want


def test_the_omnibus_table_shows_the_direction(report: dict[str, Any]) -> None:
    tables = {b.title: b for b in blocks(report) if isinstance(b, Table)}
    shown = 0
    for i, metric in enumerate(report["metrics"], 1):
        table = tables[f"Table {i}.3: across levels, {metric['label']}"]
        column = table.header[0].index("direction")
        for row, omni in zip(table.rows, metric["omnibus"], strict=True):
            want = "n/a" if omni["reason"] is not None else omni["direction"]
            assert row[column] == want
            shown += want not in ("n/a", "none")
    assert shown  # some are significant, with a direction
