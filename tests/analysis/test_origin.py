"""The `origin` of a run in the runs database: `real` for imported recordings, `sim` otherwise."""

from __future__ import annotations

from pathlib import Path

import duckdb
import pytest

from spice.analysis.ingest import ingest_runs
from spice.analysis.schema import RUNS_COLUMNS
from spice.errors import LogError
from spice.events import StateChanged, TaskAssigned, TaskCompleted
from spice.log import RunMetadata
from tests.analysis.conftest import Fixtures, write_log

_S = 1_000_000_000


def imported_log(path: Path, tasks: int) -> Path:
    """A log as `spice import` writes one: the recording's events, metadata naming the bag."""
    events = []
    for i in range(tasks):
        t = (10 + 60 * i) * _S
        events += [
            TaskAssigned(t_ns=t, source="polybot03", carrier="polybot03", task_id=i,
                         variant="", stages=()),
            StateChanged(t_ns=t + _S, source="polybot03", old="READY_FOR_TASK", new="ENQUEUED"),
            StateChanged(t_ns=t + 9 * _S, source="polybot03", old="ENQUEUED", new="PROCESSING"),
            TaskCompleted(t_ns=t + 50 * _S, source="polybot03", carrier="polybot03",
                          task_id=i, variant="", steps=()),
        ]  # fmt: skip
    meta = {"run_id": f"real-{path.stem}", "imported_from": "/lab/2023-05-04_run3"}
    return write_log(path, events, meta)


def test_origin_groups_real_and_simulated_runs(fixtures: Fixtures, tmp_path: Path) -> None:
    sim = fixtures.simulated[0]
    real = imported_log(tmp_path / "real.mcap", tasks=3)
    db = tmp_path / "runs.duckdb"
    report = ingest_runs([sim, real], db)
    assert not report.failed and len(report.added) == 2
    con = duckdb.connect(str(db), read_only=True)
    rows = con.execute(
        "SELECT r.origin, count(*), sum(m.tasks_completed) FROM runs AS r "
        "JOIN run_metrics_over(NULL) AS m USING (run_id) GROUP BY r.origin ORDER BY r.origin"
    ).fetchall()
    simulated = con.execute(
        "SELECT tasks_completed FROM run_metrics_over(NULL) JOIN runs USING (run_id) "
        "WHERE file = ?",
        [str(sim.resolve())],
    ).fetchone()
    con.close()
    assert simulated is not None
    assert rows == [("real", 1, 3), ("sim", 1, simulated[0])]


def test_the_metadata_decides_the_origin() -> None:
    def run_origin(path: str, record: dict[str, str]) -> str:
        return RunMetadata.decode(record, path).run_origin(path)

    assert run_origin("a.mcap", {}) == "sim"
    assert run_origin("a.mcap", {"imported_from": "bag/"}) == "real"
    assert run_origin("a.mcap", {"origin": "real"}) == "real"
    with pytest.raises(LogError, match=r"a\.mcap: metadata origin='robot' is not an origin"):
        run_origin("a.mcap", {"origin": "robot"})


def test_a_database_of_an_earlier_version_gets_the_column(
    fixtures: Fixtures, tmp_path: Path
) -> None:
    db = tmp_path / "old.duckdb"
    real = imported_log(tmp_path / "real.mcap", tasks=1)
    ingest_runs([fixtures.simulated[0], real], db)
    con = duckdb.connect(str(db))
    con.execute("ALTER TABLE runs DROP COLUMN origin")  # as an earlier ingest made it
    con.close()
    later = imported_log(tmp_path / "later.mcap", tasks=2)
    report = ingest_runs([fixtures.simulated[0], real, later], db)
    assert not report.failed and report.unchanged == 2 and len(report.added) == 1
    con = duckdb.connect(str(db), read_only=True)
    origins = con.execute("SELECT run_id, origin FROM runs ORDER BY run_id").fetchall()
    con.close()
    assert origins == [("lab-stap-3-s2-d240", "sim"), ("real-later", "real"), ("real-real", "real")]
    assert "origin" in dict(RUNS_COLUMNS)


def test_a_database_of_an_earlier_version_gets_the_profile_column(
    fixtures: Fixtures, tmp_path: Path
) -> None:
    db = tmp_path / "old.duckdb"
    ingest_runs([fixtures.simulated[0]], db)
    con = duckdb.connect(str(db))
    con.execute("ALTER TABLE runs DROP COLUMN profile")  # as an ingest before it made it
    con.close()
    later = imported_log(tmp_path / "later.mcap", tasks=2)
    report = ingest_runs([fixtures.simulated[0], later], db)
    assert not report.failed and report.unchanged == 1 and len(report.added) == 1
    con = duckdb.connect(str(db), read_only=True)
    rows = con.execute("SELECT run_id, profile FROM runs ORDER BY run_id").fetchall()
    con.close()
    # Not known for the run already in; an imported run records no profile either.
    assert rows == [("lab-stap-3-s2-d240", None), ("real-later", None)]
