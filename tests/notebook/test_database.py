"""`spice.connect`: SQL to DataFrames on a connection with the limits of `spice sql`."""

from __future__ import annotations

import shutil
from pathlib import Path

import pandas as pd
import pytest

import spice
from spice.analysis.database import DatabaseError
from spice.analysis.ingest import ingest_runs
from spice.errors import UsageError
from tests.notebook.conftest import Made


def test_sql_gives_a_frame(made: Made) -> None:
    with spice.connect(made.db) as db:
        runs = db.sql("SELECT run_id, strategy, carriers FROM runs")
        poses = db.sql("SELECT count(*) AS n FROM fleet_pose")
        assert "run_metrics" in db.tables() and "fleet_pose" in db.tables()
    assert isinstance(runs, pd.DataFrame)
    assert runs.to_dict("records") == [
        {"run_id": "lab-stap-3-s1-d60", "strategy": "stap", "carriers": 3}
    ]
    assert poses.n.tolist() == [spice.open(made.run).topics["/fleet/pose"]]


def test_the_sql_metrics_agree_with_the_run_s(made: Made) -> None:
    with spice.connect(made.db) as db:
        row = db.sql("SELECT * FROM run_metrics").iloc[0]
    metrics = spice.open(made.run).metrics()
    assert row.tasks_completed == metrics["tasks_completed"]
    assert row.mean_task_time_s == pytest.approx(metrics["mean_task_time_s"])


@pytest.mark.parametrize(
    ("sql", "message"),
    [
        ("CREATE TABLE t (x INTEGER)", "read-only"),
        ("SELECT * FROM read_csv('/etc/hostname')", "disabled"),
        ("SET memory_limit = '8GB'", "locked"),
        ("SELECT * FROM no_such_table", "no_such_table"),
    ],
)
def test_it_allows_what_spice_sql_allows_by_default(made: Made, sql: str, message: str) -> None:
    with spice.connect(made.db) as db, pytest.raises(DatabaseError, match=message) as caught:
        db.sql(sql)
    assert "\n" not in str(caught.value)


def test_a_statement_without_a_result_is_an_empty_frame(made: Made) -> None:
    with spice.connect(made.db) as db:
        assert db.sql("CHECKPOINT").empty


def test_a_query_past_its_time_limit_is_stopped(made: Made) -> None:
    slow = "SELECT count(*) FROM range(100000000000) a"
    with spice.connect(made.db, timeout_s=0.2) as db, pytest.raises(DatabaseError) as caught:
        db.sql(slow)
    assert "time limit of 0.2 s" in str(caught.value)


def test_a_closed_database_is_let_go(made: Made, tmp_path: Path) -> None:
    copy = Path(shutil.copy(made.db, tmp_path / "runs.duckdb"))
    db = spice.connect(copy)
    assert repr(db) == f"<spice.Database {str(copy)!r} (read-only)>"
    db.close()
    db.close()
    assert repr(db).endswith("(closed)>")
    with pytest.raises(UsageError, match="the database is closed"):
        db.sql("SELECT 1")
    report = ingest_runs([made.run], copy)  # a writer can have it again
    assert not report.failed


def test_a_missing_database_says_how_to_make_one(tmp_path: Path) -> None:
    missing = tmp_path / "none.duckdb"
    with pytest.raises(DatabaseError, match=r"no such database; make one with `spice ingest"):
        spice.connect(missing)


def test_a_file_that_is_no_database_is_refused(made: Made) -> None:
    with pytest.raises(DatabaseError, match="not a DuckDB database"):
        spice.connect(made.run)


@pytest.mark.parametrize("timeout_s", [0.0, -1.0, float("nan")])
def test_a_time_limit_must_be_positive(made: Made, timeout_s: float) -> None:
    with pytest.raises(UsageError, match=r"timeout_s=.*expected seconds above 0"):
        spice.connect(made.db, timeout_s=timeout_s)
