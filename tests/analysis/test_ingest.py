"""`spice ingest`: typed tables, idempotence, replacement in one transaction, bad files."""

from __future__ import annotations

import os
import pty
import shutil
from pathlib import Path
from typing import Any

import duckdb
import msgspec
import pytest
from tqdm import tqdm

from spice.analysis import _write
from spice.analysis.ingest import ingest_runs
from spice.analysis.schema import _table, event_tables, table_name
from spice.events import CATALOG, PlanEmitted, RunStarted
from spice.kernel.config import RunConfig
from spice.log import LogReader, read_events
from spice.progress import progress
from spice.runtime.simulation import simulate
from tests.analysis.conftest import Fixtures, spice


def query(db: Path, sql: str, *params: Any) -> list[tuple[Any, ...]]:
    con = duckdb.connect(str(db), read_only=True)
    try:
        return con.execute(sql, list(params)).fetchall()
    finally:
        con.close()


def counts(db: Path) -> dict[str, int]:
    return {
        t: query(db, f'SELECT count(*) FROM "{t}"')[0][0]
        for t in ["runs", *(e.name for e in event_tables())]
    }


def short_run(path: Path, seed: int = 1, duration: float = 20.0, jitter: float = 0.0) -> Path:
    """A 3-carrier run; `jitter` (processing jitter, s, in a profile file named `p` beside
    it) gives other bytes under the same run id."""
    profile = "ideal"
    if jitter:
        profile_file = path.parent / "p.toml"
        profile_file.write_text(f'name = "p"\n[spread]\nprocessing_jitter_s = {jitter}\n')
        profile = str(profile_file)
    config = RunConfig(carriers=3, duration_s=duration, seed=seed, profile=profile)
    simulate(config, path, overwrite=True)
    return path


def test_every_event_type_has_a_table_named_after_its_topic(fixtures: Fixtures) -> None:
    tables = {row[0] for row in query(fixtures.db, "SELECT table_name FROM duckdb_tables()")}
    assert {table_name(topic) for topic in CATALOG} <= tables
    assert table_name("/fleet/pose") == "fleet_pose"


def test_columns_are_typed_from_the_event_fields(fixtures: Fixtures) -> None:
    def types(table: str) -> dict[str, str]:
        return dict(query(fixtures.db, f"SELECT column_name, column_type FROM (DESCRIBE {table})"))

    pose = types("fleet_pose")
    assert pose == {
        "run_id": "VARCHAR", "seq": "BIGINT", "t_ns": "BIGINT", "source": "VARCHAR",
        "carrier": "VARCHAR", "x": "DOUBLE", "y": "DOUBLE", "theta": "DOUBLE",
        "v": "DOUBLE", "omega": "DOUBLE",
    }  # fmt: skip
    assert types("sim_contact")["a_can_escape"] == "BOOLEAN"
    assert types("traffic_plan")["waypoints"] == "STRUCT(x DOUBLE, y DOUBLE)[]"
    assert types("production_task_assigned")["stages"] == "VARCHAR[][]"
    assert types("production_task_completed")["steps"] == "VARCHAR[]"
    assert types("run_started")["versions"] == 'STRUCT("name" VARCHAR, "version" VARCHAR)[]'
    assert types("run_started")["event_run_id"] == "VARCHAR"  # its own field, beside the key


class Inner(msgspec.Struct):
    a: int
    b: tuple[str, ...]


class Sample(msgspec.Struct):
    n: int | None
    grid: tuple[tuple[int, ...], ...]
    inner: Inner
    free: dict[str, int]
    either: int | str
    seq: int


def test_field_types_map_to_duckdb_types() -> None:
    columns = {c.name: (c.sql_type, c.kind, c.nullable) for c in _table("/x/y", Sample).columns}  # type: ignore[arg-type]
    assert columns == {
        "n": ("BIGINT", "nullable", True),
        "grid": ("BIGINT[][]", "json", False),
        "inner": ('STRUCT("a" BIGINT, "b" VARCHAR[])', "json", False),
        "free": ("JSON", "json", True),
        "either": ("JSON", "json", True),
        "event_seq": ("BIGINT", "int", False),
    }


def test_each_run_has_every_event_of_its_log_in_order(fixtures: Fixtures) -> None:
    for path in fixtures.simulated:
        with LogReader(path) as log:
            topics = log.topics()
        (run_id,) = query(fixtures.db, "SELECT run_id FROM runs WHERE file = ?", str(path))[0]
        for topic, count in topics.items():
            if topic.startswith("/scene/"):
                continue  # viewer channels: no events, no table
            table = table_name(topic)
            rows = query(fixtures.db, f"SELECT count(*) FROM {table} WHERE run_id = ?", run_id)
            assert rows[0][0] == count, topic
        events = read_events(path)
        seqs = query(
            fixtures.db, "SELECT seq, t_ns FROM fleet_pose WHERE run_id = ? ORDER BY seq", run_id
        )
        assert [t for _, t in seqs] == sorted(t for _, t in seqs)
        first = query(
            fixtures.db, "SELECT seq, event_run_id FROM run_started WHERE run_id = ?", run_id
        )
        assert first == [(0, run_id)] and isinstance(events[0], RunStarted)


def test_lists_and_structs_come_back_as_written(fixtures: Fixtures) -> None:
    path = fixtures.simulated[0]
    plans = [e for e in read_events(path, ["/traffic/plan"]) if isinstance(e, PlanEmitted)]
    rows = query(
        fixtures.db,
        "SELECT p.waypoints FROM traffic_plan p JOIN runs r USING (run_id) WHERE r.file = ? "
        "ORDER BY p.seq",
        str(path),
    )
    want = [[msgspec.to_builtins(w) for w in p.waypoints] for p in plans]
    assert [row[0] for row in rows] == want


def test_the_runs_table(fixtures: Fixtures) -> None:
    rows = query(
        fixtures.db,
        "SELECT strategy, carriers, seed, duration_s, clean, parent_run, fork_ns, imported_from,"
        " digest FROM runs WHERE file = ?",
        str(fixtures.simulated[1]),
    )
    assert rows == [("stap", 4, 3, 620.0, True, None, None, None, rows[0][-1])]
    assert len(rows[0][-1]) == 64  # SHA-256, hex


def test_a_crashed_run_ingests_its_readable_part(fixtures: Fixtures) -> None:
    ((clean, reason, events, carriers),) = query(
        fixtures.db,
        "SELECT clean, end_reason, events, carriers FROM runs WHERE file = ?",
        str(fixtures.crashed),
    )
    assert not clean and reason and carriers == 3
    assert events == len(read_events(fixtures.crashed)) > 0


def test_a_second_ingest_skips_every_run(fixtures: Fixtures, db_copy: Path) -> None:
    before = counts(db_copy)
    report = ingest_runs([fixtures.folder / "runs"], db_copy)
    assert (report.added, report.replaced, report.failed) == ([], [], [])
    assert report.unchanged == len(fixtures.logs)
    assert counts(db_copy) == before


def test_a_changed_file_replaces_its_rows(tmp_path: Path) -> None:
    db = tmp_path / "runs.duckdb"
    run = short_run(tmp_path / "run.mcap", jitter=0.5)
    first = ingest_runs([run], db)
    assert len(first.added) == 1
    short_run(run, jitter=2.0)  # the same run id, other bytes
    report = ingest_runs([tmp_path], db)
    assert report.replaced == first.added and report.added == []
    with LogReader(run) as log:
        assert query(db, "SELECT count(*) FROM fleet_pose")[0][0] == log.topics()["/fleet/pose"]
    assert query(db, "SELECT count(*) FROM runs")[0][0] == 1
    for table in event_tables():  # no run has an event twice
        dup = f"SELECT count(*) FROM {table.name} GROUP BY run_id, seq HAVING count(*) > 1"
        assert query(db, dup) == []
    assert ingest_runs([run], db).unchanged == 1


def test_a_failed_replacement_keeps_the_old_rows(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    db = tmp_path / "runs.duckdb"
    run = short_run(tmp_path / "run.mcap", jitter=0.5)
    ingest_runs([run], db)
    before = counts(db)
    short_run(run, jitter=2.0)
    real = _write._insert_sql

    def broken(table: Any) -> str:  # the last table of the run fails to insert
        return real(table) + (" WHERE no_such_column" if table.name == "run_ended" else "")

    monkeypatch.setattr(_write, "_insert_sql", broken)
    report = ingest_runs([run], db)
    assert report.replaced == [] and len(report.failed) == 1
    assert "no_such_column" in report.failed[0][1]
    assert counts(db) == before


def test_a_second_file_with_the_same_run_id_is_refused(
    fixtures: Fixtures, db_copy: Path, tmp_path: Path
) -> None:
    twin = tmp_path / "twin.mcap"
    data = bytearray(fixtures.simulated[0].read_bytes())
    twin.write_bytes(bytes(data) + b"\0")  # other bytes, the same run
    report = ingest_runs([twin], db_copy)
    assert report.ok == 0
    assert "already in the database from" in report.failed[0][1]


def test_a_moved_file_is_followed(tmp_path: Path) -> None:
    db = tmp_path / "runs.duckdb"
    run = short_run(tmp_path / "a.mcap")
    ingest_runs([run], db)
    moved = run.rename(tmp_path / "b.mcap")
    report = ingest_runs([moved], db)
    assert report.unchanged == 1
    assert query(db, "SELECT file FROM runs") == [(str(moved.resolve()),)]


def test_bad_files_are_counted_and_reported_one_line_each(tmp_path: Path) -> None:
    good = short_run(tmp_path / "good.mcap")
    (tmp_path / "notes.mcap").write_text("not a log")
    (tmp_path / "empty.mcap").write_bytes(b"")
    (tmp_path / "none").mkdir()
    result = spice("ingest", str(tmp_path), str(tmp_path / "none"), str(tmp_path / "missing"),
                   "--db", str(tmp_path / "runs.duckdb"))  # fmt: skip
    assert result.returncode == 0, result.stderr
    lines = [line for line in result.stderr.splitlines() if line.startswith("spice: skipped")]
    assert len(lines) == 4
    assert any("notes.mcap: not an MCAP file" in line for line in lines)
    assert "1 runs added" in result.stdout and "4 failed" in result.stdout
    assert query(tmp_path / "runs.duckdb", "SELECT file FROM runs") == [(str(good.resolve()),)]


def test_nothing_ingestable_exits_2(tmp_path: Path) -> None:
    (tmp_path / "bad.mcap").write_text("not a log")
    result = spice("ingest", str(tmp_path / "bad.mcap"), "--db", str(tmp_path / "runs.duckdb"))
    assert result.returncode == 2
    assert result.stderr.strip().splitlines()[-1].startswith("spice: error: nothing was ingested")


def test_the_progress_bar_goes_to_stderr(tmp_path: Path) -> None:
    run = short_run(tmp_path / "a.mcap")
    # On a terminal, tqdm's bar (drawn on the terminal's stderr, never stdout).
    master, slave = pty.openpty()
    try:
        with os.fdopen(os.dup(slave), "w") as terminal:
            assert isinstance(progress([1, 2], desc="ingest", file=terminal), tqdm)
    finally:
        os.close(slave)
        os.close(master)
    # In a log (not a terminal): no carriage-return redraws, the summary alone on stdout.
    result = spice("ingest", str(run), "--db", str(tmp_path / "runs.duckdb"))
    assert result.returncode == 0 and "\r" not in result.stderr
    assert result.stdout.count("\n") == 1 and "1 runs added" in result.stdout
    quiet = spice("ingest", str(run), "--db", str(tmp_path / "runs.duckdb"), "--no-progress")
    assert quiet.stderr == "" and "1 unchanged" in quiet.stdout


def test_a_copy_under_another_name_is_the_same_run(
    fixtures: Fixtures, db_copy: Path, tmp_path: Path
) -> None:
    copy = Path(shutil.copy(fixtures.simulated[0], tmp_path / "copy.mcap"))
    assert ingest_runs([copy], db_copy).unchanged == 1


def test_a_run_that_fails_to_write_fails_alone(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    good = short_run(tmp_path / "a.mcap", seed=1)
    bad = short_run(tmp_path / "b.mcap", seed=2)
    real = _write.stack

    def stack(runs: list[Any], table: str) -> Any:
        if table == "fleet_pose" and any("-s2-" in run.run_id for run in runs):
            raise duckdb.ConversionException("cannot convert this run")
        return real(runs, table)

    monkeypatch.setattr(_write, "stack", stack)
    report = ingest_runs([good, bad], tmp_path / "runs.duckdb")  # one batch, then each alone
    assert report.added == ["lab-stap-3-s1-d20"]
    assert report.failed == [(bad, "cannot convert this run")]
    assert query(tmp_path / "runs.duckdb", "SELECT DISTINCT run_id FROM fleet_pose") == [
        ("lab-stap-3-s1-d20",)
    ]
