"""`spice sql`: output formats, the read-only guarantees, errors, time limit, concurrency."""

from __future__ import annotations

import csv
import json
import subprocess
import sys
from pathlib import Path

import duckdb
import pytest

from spice.kernel.config import RunConfig
from spice.runtime.simulation import simulate
from tests.analysis.conftest import Fixtures, spice

ORDERED = "SELECT run_id, carriers, clean FROM runs ORDER BY run_id"


def one_error_line(result: subprocess.CompletedProcess[str]) -> str:
    assert result.returncode == 2, result
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith("spice: error: ")
    return lines[0]


def test_an_aligned_table(fixtures: Fixtures) -> None:
    result = spice("sql", str(fixtures.db), ORDERED)
    assert result.returncode == 0, result.stderr
    header, rule, *rows, footer = result.stdout.splitlines()
    assert header.split() == ["run_id", "carriers", "clean"]
    assert set(rule) <= {"-", " "}
    assert footer == f"({len(fixtures.logs)} rows)"
    # Every value starts or ends under its column: numbers right, text left.
    carriers_end = header.index("carriers") + len("carriers")
    for row in rows:
        assert row[carriers_end - 1].isdigit() and row[carriers_end] == " "
        assert row.split()[2] in ("true", "false")


def test_csv_and_json_files_have_every_row(fixtures: Fixtures, tmp_path: Path) -> None:
    con = duckdb.connect(str(fixtures.db), read_only=True)
    want = con.execute(ORDERED).fetchall()
    con.close()
    out = tmp_path / "runs.csv"
    result = spice("sql", str(fixtures.db), ORDERED, "--format", "csv", "-o", str(out))
    assert result.returncode == 0, result.stderr
    with open(out, newline="") as f:
        rows = list(csv.reader(f))
    assert rows[0] == ["run_id", "carriers", "clean"]
    assert rows[1:] == [[r, str(c), "true" if k else "false"] for r, c, k in want]
    out = tmp_path / "runs.json"
    assert (
        spice("sql", str(fixtures.db), ORDERED, "--format", "json", "-o", str(out)).returncode == 0
    )
    assert json.loads(out.read_text()) == [
        {"run_id": r, "carriers": c, "clean": k} for r, c, k in want
    ]


def test_json_to_stdout(fixtures: Fixtures) -> None:
    sql = """SELECT 1.5 AS x, NULL AS y, [1, 2] AS z, '{"a": [1]}'::JSON AS j"""
    result = spice("sql", str(fixtures.db), sql, "--format", "json")
    assert json.loads(result.stdout) == [{"x": 1.5, "y": None, "z": [1, 2], "j": {"a": [1]}}]


def test_parquet_keeps_the_column_types(fixtures: Fixtures, tmp_path: Path) -> None:
    out = tmp_path / "plans.parquet"
    sql = "SELECT run_id, seq, waypoints, t_ns / 1e9 AS t_s FROM traffic_plan ORDER BY run_id, seq"
    result = spice("sql", str(fixtures.db), sql, "--format", "parquet", "-o", str(out))
    assert result.returncode == 0, result.stderr
    con = duckdb.connect()
    types = dict(con.execute(f"SELECT column_name, column_type FROM (DESCRIBE '{out}')").fetchall())
    assert types == {
        "run_id": "VARCHAR",
        "seq": "BIGINT",
        "waypoints": "STRUCT(x DOUBLE, y DOUBLE)[]",
        "t_s": "DOUBLE",
    }
    got = con.execute(f"SELECT * FROM '{out}'").fetchall()
    con.close()
    con = duckdb.connect(str(fixtures.db), read_only=True)
    assert got == con.execute(sql).fetchall()
    con.close()


def test_parquet_needs_a_file(fixtures: Fixtures) -> None:
    assert "needs -o FILE" in one_error_line(
        spice("sql", str(fixtures.db), "SELECT 1", "--format", "parquet")
    )


def test_a_bad_query_gets_duckdb_s_message_on_one_line(fixtures: Fixtures) -> None:
    line = one_error_line(spice("sql", str(fixtures.db), "SELEC 1"))
    assert "Parser Error" in line and "SELEC" in line
    line = one_error_line(spice("sql", str(fixtures.db), "SELECT * FROM no_such_table"))
    assert "no_such_table does not exist" in line


# -- read-only by default ------------------------------------------------------


def test_writing_a_file_is_refused(fixtures: Fixtures, tmp_path: Path) -> None:
    target = tmp_path / "leak.csv"
    for flags in ((), ("--allow-write",)):  # not even with --allow-write
        line = one_error_line(spice("sql", str(fixtures.db), f"COPY runs TO '{target}'", *flags))
        assert "disabled by configuration" in line
        assert not target.exists()


def test_reading_etc_passwd_is_refused(fixtures: Fixtures) -> None:
    line = one_error_line(spice("sql", str(fixtures.db), "SELECT * FROM read_csv('/etc/passwd')"))
    assert "/etc/passwd" in line and "disabled by configuration" in line
    line = one_error_line(spice("sql", str(fixtures.db), "SELECT * FROM read_text('/etc/passwd')"))
    assert "disabled by configuration" in line


@pytest.mark.parametrize(
    "statement", ["INSTALL httpfs", "LOAD httpfs", "INSTALL spatial FROM core"]
)
def test_installing_or_loading_an_extension_is_refused(fixtures: Fixtures, statement: str) -> None:
    assert "disabled" in one_error_line(spice("sql", str(fixtures.db), statement))


@pytest.mark.parametrize(
    "statement",
    [
        "SET memory_limit = '64GB'",
        "SET enable_external_access = true",
        "SET lock_configuration = false",
        "RESET memory_limit",
        "PRAGMA threads = 1",
    ],
)
def test_changing_a_setting_is_refused(fixtures: Fixtures, statement: str) -> None:
    for flags in ((), ("--allow-write",)):
        assert "configuration has been locked" in one_error_line(
            spice("sql", str(fixtures.db), statement, *flags)
        )


def test_the_database_itself_is_read_only(fixtures: Fixtures) -> None:
    for statement in ("CREATE TABLE t AS SELECT 1", "DELETE FROM runs", "DROP VIEW run_metrics"):
        assert "read-only mode" in one_error_line(spice("sql", str(fixtures.db), statement))
    line = one_error_line(spice("sql", str(fixtures.db), "ATTACH '/tmp/other.duckdb'"))
    assert "disabled by configuration" in line


def test_allow_write_lifts_only_the_read_only_part(db_copy: Path) -> None:
    result = spice(
        "sql", str(db_copy), "CREATE TABLE notes AS SELECT 'ok' AS note", "--allow-write"
    )
    assert result.returncode == 0, result.stderr
    assert spice("sql", str(db_copy), "SELECT note FROM notes").stdout.splitlines()[2] == "ok"


def test_a_memory_limit_is_set(fixtures: Fixtures) -> None:
    result = spice(
        "sql", str(fixtures.db), "SELECT current_setting('memory_limit')", "--memory-limit", "500MB"
    )
    assert result.stdout.splitlines()[2].strip() == "476.8 MiB"


def test_a_slow_query_is_stopped_at_its_time_limit(fixtures: Fixtures) -> None:
    slow = "SELECT count(*) FROM range(100000000) a, range(100000) b WHERE a.range + b.range = -1"
    line = one_error_line(spice("sql", str(fixtures.db), slow, "--timeout", "0.5", timeout=60))
    assert "time limit of 0.5 s" in line


def test_a_missing_database(tmp_path: Path) -> None:
    assert "no such database" in one_error_line(
        spice("sql", str(tmp_path / "none.duckdb"), "SELECT 1")
    )


# -- several processes ---------------------------------------------------------

BUSY = "SELECT count(*) FROM range(30000000) a WHERE a.range % 7 = 3"


def test_two_readers_at_the_same_time(fixtures: Fixtures) -> None:
    # A third reader holds the file the whole time: the two commands must share it.
    holder = duckdb.connect(str(fixtures.db), read_only=True)
    try:
        readers = [
            subprocess.Popen(
                [
                    sys.executable,
                    "-m",
                    "spice",
                    "sql",
                    str(fixtures.db),
                    f"{BUSY} UNION ALL SELECT count(*) FROM fleet_pose",
                ],
                stdout=subprocess.PIPE,
                stderr=subprocess.PIPE,
                text=True,
            )
            for _ in range(2)
        ]
        outputs = [reader.communicate(timeout=120) for reader in readers]
    finally:
        holder.close()
    for reader, (out, err) in zip(readers, outputs, strict=True):
        assert reader.returncode == 0, err
        assert "(2 rows)" in out


def test_ingest_while_a_reader_holds_the_file_fails_cleanly(
    fixtures: Fixtures, db_copy: Path, tmp_path: Path
) -> None:
    before = duckdb.connect(str(db_copy), read_only=True)
    counts = before.execute(
        "SELECT (SELECT count(*) FROM runs), (SELECT count(*) FROM fleet_pose)"
    ).fetchone()
    try:
        new = tmp_path / "new.mcap"
        simulate(RunConfig(carriers=3, duration_s=10, seed=77), new)
        result = spice("ingest", str(new), "--db", str(db_copy), "--no-progress")
    finally:
        before.close()
    line = one_error_line(result)
    assert "the database is in use by process" in line and "close the readers" in line
    after = duckdb.connect(str(db_copy), read_only=True)
    try:
        assert (
            after.execute(
                "SELECT (SELECT count(*) FROM runs), (SELECT count(*) FROM fleet_pose)"
            ).fetchone()
            == counts
        )
        assert after.execute("SELECT count(*) FROM run_metrics").fetchone() == (counts[0],)
    finally:
        after.close()
