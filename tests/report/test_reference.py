"""The shipped reference (the lab report's findings as data) and how a bad one is refused.

The file is read here again with tomllib, and checked against the report's
own rules: every finding's p is its table row's applying cell, its direction
agrees with its significance, and the '-' cells of tables 5.1-5.3 are where
SPICE's taxonomy says a category does not apply.
"""

from __future__ import annotations

import tomllib
from pathlib import Path

import pytest

from spice.analysis.taxonomy import CATEGORIES, applies, stepped
from spice.report.document_data import DEFAULT_METRICS, ReportError
from spice.report.reference import SHIPPED, load_reference, shipped_names

PAPER = SHIPPED / "paper.toml"


def raw() -> str:
    return PAPER.read_text(encoding="utf-8")


def test_the_paper_is_shipped_and_covers_every_metric() -> None:
    assert "paper" in shipped_names()
    ref = load_reference("paper")
    with PAPER.open("rb") as f:
        data = tomllib.load(f)
    assert [f.id for f in ref.findings] == [f["id"] for f in data["finding"]]
    assert len(ref.findings) == 59
    assert {f.metric for f in ref.findings} == set(DEFAULT_METRICS)
    # Every kind of claim the text makes is there.
    assert {f.direction for f in ref.findings} == {
        "higher", "lower", "differs", "none", "rises", "peaks at 4",
    }  # fmt: skip
    assert ref.file == "spice/data/reference/paper.toml" and len(ref.sha256) == 64
    assert ref.strategies == ("fpsp-sq", "fpsp-dq", "stap") and ref.carriers == (3, 4, 5)
    # Pairs are split, one claim per test: 'all p<0.001' for occupancy is four findings.
    occupancy = [f for f in ref.findings if f.metric == "mean_occupancy_pct" and f.kind == "pair"
                 and f.direction == "lower"]  # fmt: skip
    assert len(occupancy) == 4 and all(f.p.text == "< 0.001" for f in occupancy)


def test_each_p_is_its_table_rows_applying_cell() -> None:
    with PAPER.open("rb") as f:
        findings = tomllib.load(f)["finding"]
    for f in findings:
        parametric = "t" if f["kind"] == "pair" else "anova"
        other = "mann_whitney" if f["kind"] == "pair" else "kruskal"
        applying = other if f["table"][parametric].endswith("*") else parametric
        assert f["table"][applying] == f["p"], f["id"]
        significant = f["p"].startswith("<") or float(f["p"]) < 0.05
        assert significant == (f["direction"] != "none"), f["id"]


def test_the_dashes_of_tables_5_1_to_5_3_are_the_taxonomys() -> None:
    ref = load_reference("paper")
    assert [t.table for t in ref.errors] == ["5.1", "5.2", "5.3"]
    for table in ref.errors:
        assert list(table.counts) == list(CATEGORIES)
        for i, name in enumerate(table.strategies):
            kind = stepped(name)
            assert kind is not None
            for category, cells in table.counts.items():
                assert (cells[i] is None) == (not applies(category, kind)), (table.table, name)
    assert ref.errors[2].counts["stuck in workstation"] == (8, 28, None)


@pytest.mark.parametrize(
    ("old", "new", "says"),
    [
        ('direction = "peaks at 4"', 'direction = "peaks"', "direction = 'peaks': expected one of"),
        ('p = "0.032"', 'p = "0.036"', "p = '0.036': expected its table's t-test cell '0.032'"),
        ('test = "t-test"', 'test = "mann-whitney"', "expected the test not marked * in its"),
        ('p = "0.682"', 'p = "0.002"', "expected its table's"),
        (
            '"unable to move" = [1, 2, "-"]',
            '"unable to move" = [1, "x", "-"]',
            "counts.unable to move",
        ),
        ('"unable to move" = [1, 2, "-"]', "", "expected a row for every category"),
        ("alpha = 0.05", "alpha = 5", "alpha = 5.0: expected a significance level"),
        ('name = "paper"', 'name = "paper"\ncolour = "red"', "colour: expected a known key"),
        (
            'id = "tasks-c4-fpsp-sq-vs-fpsp-dq"',
            'id = "tasks-c3-fpsp-sq-vs-fpsp-dq"',
            "each id once",
        ),
        ('metric = "tasks_completed"', 'metric = "tasks"', "metric = 'tasks': expected one of"),
    ],
)
def test_a_bad_reference_is_one_line_naming_file_and_field(
    tmp_path: Path, old: str, new: str, says: str
) -> None:
    text = raw()
    assert old in text
    bad = tmp_path / "bad.toml"
    bad.write_text(text.replace(old, new, 1), encoding="utf-8")
    with pytest.raises(ReportError) as caught:
        load_reference(str(bad))
    message = str(caught.value)
    assert message.startswith(f"{bad}: ") and "\n" not in message
    assert says in message


def test_a_significant_finding_must_say_which_way(tmp_path: Path) -> None:
    text = raw().replace('direction = "higher"', 'direction = "none"', 1)
    bad = tmp_path / "bad.toml"
    bad.write_text(text, encoding="utf-8")
    with pytest.raises(ReportError, match=r"direction = 'none': expected a direction for p"):
        load_reference(str(bad))
