"""Every query of docs/sql.md runs against the fixture database, so the page cannot rot."""

from __future__ import annotations

import re
from pathlib import Path

import duckdb
import pytest

from spice.analysis.database import connect_for_queries
from spice.analysis.export import export_parquet
from spice.analysis.query import fetch_all, run_query
from tests.analysis.conftest import Fixtures

DOC = Path(__file__).resolve().parents[2] / "docs" / "sql.md"
BLOCK = re.compile(r"^```(sql[^\n]*)\n(.*?)^```", re.S | re.M)
BLOCKS = [(info.strip(), sql) for info, sql in BLOCK.findall(DOC.read_text(encoding="utf-8"))]


def test_the_page_has_its_questions() -> None:
    assert len(BLOCKS) >= 7
    text = DOC.read_text(encoding="utf-8")
    for question in (
        "Throughput",
        "slowest workstation",
        "heat grid",
        "waited most",
        "Where carriers wait",
    ):
        assert question in text


@pytest.mark.parametrize(
    "sql", [sql for info, sql in BLOCKS if info == "sql"], ids=lambda s: s.split()[1]
)
def test_a_query_of_the_page_runs_through_spice_sql(fixtures: Fixtures, sql: str) -> None:
    con = connect_for_queries(fixtures.db)  # the connection `spice sql` uses
    try:
        result = run_query(con, sql, fetch_all)
    finally:
        con.close()
    assert result.rows, "the fixtures should give every question an answer"


def test_the_parquet_query_reads_an_export(fixtures: Fixtures, tmp_path: Path) -> None:
    (sql,) = [sql for info, sql in BLOCKS if info == "sql parquet"]
    export_parquet(fixtures.simulated, tmp_path / "runs-parquet")
    con = duckdb.connect()
    try:
        rows = con.execute(sql.replace("runs-parquet/", f"{tmp_path}/runs-parquet/")).fetchall()
    finally:
        con.close()
    assert [(s, c) for s, c, _, _ in rows] == [("stap", 3), ("stap", 4), ("stap", 5)]
