"""`run_metrics` (SQL) and `spice metrics` (the Python fold): two paths to the same numbers."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import duckdb
import pytest

from spice.analysis import metrics_of_log
from spice.analysis.database import connect_for_queries
from spice.cli import main
from tests.analysis.conftest import Fixtures

METRICS = (
    "tasks_completed",
    "mean_task_time_s",
    "mean_cycle_time_s",
    "mean_occupancy_pct",
    "mean_enqueued_time_s",
    "contacts",
    "errors",
    "tasks_aborted",
)


def sql_metrics(db: Path, query: str) -> dict[str, dict[str, Any]]:
    con = connect_for_queries(db)
    try:
        cursor = con.execute(query)
        columns = [d[0] for d in cursor.description]
        return {row[0]: dict(zip(columns[1:], row[1:], strict=True)) for row in cursor.fetchall()}
    finally:
        con.close()


def run_ids(db: Path) -> dict[str, Path]:
    con = duckdb.connect(str(db), read_only=True)
    try:
        return {
            run: Path(file) for run, file in con.execute("SELECT run_id, file FROM runs").fetchall()
        }
    finally:
        con.close()


def assert_same(sql: dict[str, Any], python: dict[str, Any], where: str) -> None:
    for name in METRICS:
        got, want = sql[name], python[name]
        # Bit for bit: both sum exact integer ns, and occupancy in workstation order.
        assert got == want and type(got) is type(want), f"{where}: {name} {got!r} != {want!r}"


def test_the_view_has_the_seven_metrics_and_nothing_else(fixtures: Fixtures) -> None:
    con = connect_for_queries(fixtures.db)
    try:
        columns = [d[0] for d in con.execute("SELECT * FROM run_metrics").description]
    finally:
        con.close()
    assert columns == ["run_id", *METRICS]


def test_run_metrics_equals_spice_metrics_json_for_every_run(
    fixtures: Fixtures, capsys: pytest.CaptureFixture[str]
) -> None:
    runs = run_ids(fixtures.db)
    assert len(runs) == len(fixtures.logs)
    sql = sql_metrics(fixtures.db, "SELECT * FROM run_metrics")
    assert set(sql) == set(runs)
    for run_id, file in runs.items():
        capsys.readouterr()
        assert main(["metrics", str(file), "--json"]) == 0
        python = json.loads(capsys.readouterr().out)
        assert_same(sql[run_id], python, run_id)


@pytest.mark.parametrize("last_s", [None, 0, 100, 150.5, 599.5, 1e6])
def test_other_windows_through_the_macro(fixtures: Fixtures, last_s: float | None) -> None:
    arg = "NULL" if last_s is None else repr(last_s)
    sql = sql_metrics(fixtures.db, f"SELECT * FROM run_metrics_over({arg})")
    for run_id, file in run_ids(fixtures.db).items():
        python = metrics_of_log(file, last_s or None).to_json()
        assert_same(sql[run_id], python, f"{run_id} last {last_s}")


def test_the_window_macro_gives_the_window_of_spice_metrics(fixtures: Fixtures) -> None:
    sql = sql_metrics(
        fixtures.db, "SELECT run_id, start_ns / 1e9 AS s, end_ns / 1e9 AS e FROM run_window(600)"
    )
    for run_id, file in run_ids(fixtures.db).items():
        assert (sql[run_id]["s"], sql[run_id]["e"]) == metrics_of_log(file).window_s


def test_the_fixtures_exercise_every_metric(fixtures: Fixtures) -> None:
    # Agreement on zeros and NULLs alone would prove little.
    sql = sql_metrics(fixtures.db, "SELECT * FROM run_metrics_over(NULL)")
    for name in METRICS:
        assert any(row[name] for row in sql.values()), name
    hand = sql["hand-made"]
    assert hand["errors"] >= 2 and hand["contacts"] >= 3


def test_a_negative_window_is_refused(fixtures: Fixtures) -> None:
    con = connect_for_queries(fixtures.db)
    try:
        with pytest.raises(duckdb.Error, match="last_s must be seconds above 0"):
            con.execute("SELECT * FROM run_metrics_over(-1)").fetchall()
    finally:
        con.close()
