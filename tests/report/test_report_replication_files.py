"""`spice report --compare-with paper` on a real small campaign: the section in all three files.

One row per finding of the shipped data file (read here with tomllib) in
report.json, report.html and report.pdf, with the verdict the JSON gives.
"""

from __future__ import annotations

import json
import tomllib
from pathlib import Path
from typing import Any

import pytest

from spice.cli import main
from spice.report.reference import SHIPPED
from tests.report.test_report_cli import fails
from tests.report.test_report_findings import html_text
from tests.report.test_report_render import pdf_text


@pytest.fixture(scope="module")
def report(report_dir: Path) -> dict[str, Any]:
    loaded: dict[str, Any] = json.loads((report_dir / "report.json").read_text())
    return loaded


def ids() -> list[str]:
    with (SHIPPED / "paper.toml").open("rb") as f:
        return [f["id"] for f in tomllib.load(f)["finding"]]


def test_report_json_has_one_finding_per_row_of_the_data_file(report: dict[str, Any]) -> None:
    assert report["schema_version"] == 2
    rep = report["replication"]
    assert [f["id"] for f in rep["findings"]] == ids()
    assert rep["reference"]["name"] == "paper"
    verdicts = {f["verdict"] for f in rep["findings"]}
    assert verdicts <= {"matched", "not matched", "not comparable"}
    # fpsp-dq and 4 carriers are not in the fixture; fpsp-sq against stap at 3 and 5 are.
    comparable = [f for f in rep["findings"] if f["verdict"] != "not comparable"]
    assert comparable and all(
        {f["a"], f["b"]} == {"fpsp-sq", "stap"} and f["carriers"] in (3, 5) for f in comparable
    )
    assert rep["summary"]["all"]["findings"] == len(ids())
    assert rep["errors"]["summary"]["cells"] == 63


def test_html_and_pdf_have_a_row_per_finding_with_its_verdict(
    report: dict[str, Any], report_dir: Path
) -> None:
    texts = {
        "html": " ".join(html_text(report_dir).split()),
        "pdf": pdf_text((report_dir / "report.pdf").read_bytes()),
    }
    for kind, text in texts.items():
        assert "Replication of the report" in text, kind
        assert "Table R.1: verdicts" in text, kind
        for finding in report["replication"]["findings"]:
            assert text.count(f"{finding['id']}: ") == 1, (kind, finding["id"])
    html = texts["html"]
    findings = report["replication"]["findings"]
    for finding, after in zip(findings, [*findings[1:], None], strict=True):
        row = html.split(f"{finding['id']}: ", 1)[1]
        row = row if after is None else row.split(f"{after['id']}: ", 1)[0]
        assert f"{finding['verdict']}: {finding['how']}" in row, finding["id"]
        assert ("not matched: " in row) == (finding["verdict"] == "not matched"), finding["id"]
    for k in (7, 8, 9):
        assert f"Table R.{k}: table 5.{k - 6}" in texts["pdf"]


def test_bad_compare_with_values_are_one_line_and_exit_2(
    campaign: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "out"
    err = fails(["report", str(campaign), "-o", str(out), "--compare-with", "papr"], capsys)
    assert "--compare-with papr: no shipped reference of that name" in err and "paper" in err
    broken = tmp_path / "broken.toml"
    broken.write_text("name = [", encoding="utf-8")
    err = fails(["report", str(campaign), "-o", str(out), "--compare-with", str(broken)], capsys)
    assert f"{broken}: not valid TOML" in err
    assert not out.exists()  # refused before any work
    # A reference given by its path works like the shipped one.
    copy = tmp_path / "mine.toml"
    copy.write_text((SHIPPED / "paper.toml").read_text(encoding="utf-8"), encoding="utf-8")
    assert main(["report", str(campaign), "-o", str(out), "--no-progress",
                 "--compare-with", str(copy)]) == 0  # fmt: skip
    assert "compared with paper: " in capsys.readouterr().out
