"""Ingest run logs into a DuckDB database: a `runs` table, one table per event type, views.

Identity: a run is its `run_id` and lives in one file. A file is known by the
SHA-256 of its bytes (its digest): the same bytes are skipped without being
read, so a second ingest of a folder costs one hash per file; any change to
the file (one more chunk of a run still being written, a rewrite, a
truncation) changes the digest and the run's rows are replaced. The digest
covers the whole file, wall-clock metadata included: a rerun of the same
config is a changed file and replaces the earlier rows, which hold the same
decisions.

Each run is written in one transaction (delete its old rows, insert the new
ones), so a crash or a failure leaves the database with the old run or the
new one, never a mix. Rows go in with one columnar scan of a pandas
DataFrame per event table, never row by row.

A file whose run id is already in the database from another file that still
exists is refused (two files cannot both be one run); if the other file is
gone, the run was moved and the new file replaces it.
"""

from __future__ import annotations

import hashlib
import os
import sys
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import duckdb
from tqdm import tqdm

from spice.analysis._runfile import RunData, read_run
from spice.analysis.database import (
    DatabaseError,
    connect_for_ingest,
    create_schema,
    duckdb_message,
)
from spice.analysis.schema import RUNS_COLUMNS, EventTable, event_tables
from spice.errors import LogError

__all__ = ["IngestReport", "collect_logs", "file_digest", "ingest", "ingest_into"]


@dataclass
class IngestReport:
    """What one ingest did, file by file."""

    added: list[str] = field(default_factory=list)
    """Run ids ingested for the first time."""
    replaced: list[str] = field(default_factory=list)
    """Run ids whose rows were replaced by a changed file."""
    unchanged: int = 0
    """Files skipped because their digest is already in the database."""
    failed: list[tuple[Path, str]] = field(default_factory=list)
    """(file, why) of every file that could not be ingested."""
    events: int = 0
    """Events written."""

    @property
    def ok(self) -> int:
        """Files that are in the database after this ingest."""
        return len(self.added) + len(self.replaced) + self.unchanged


def collect_logs(
    paths: Iterable[str | os.PathLike[str]],
) -> tuple[list[Path], list[tuple[Path, str]]]:
    """The MCAP files named by `paths` (folders searched recursively for `*.mcap`), and the
    paths that name none, with why. Each file once, in the order given, folders sorted."""
    files: dict[Path, None] = {}
    missing: list[tuple[Path, str]] = []
    for given in map(Path, paths):
        if given.is_dir():
            found = sorted(p for p in given.rglob("*.mcap") if p.is_file())
            if not found:
                missing.append((given, "a folder without .mcap files"))
            files.update(dict.fromkeys(p.resolve() for p in found))
        elif given.exists():
            files[given.resolve()] = None
        else:
            missing.append((given, "no such file or folder"))
    return list(files), missing


def file_digest(path: Path) -> tuple[str, int]:
    """(SHA-256 of the file's bytes in hex, size in bytes)."""
    try:
        with open(path, "rb") as f:
            digest = hashlib.file_digest(f, "sha256").hexdigest()
            return digest, os.fstat(f.fileno()).st_size
    except OSError as err:
        raise LogError(f"{path}: cannot read: {err.strerror}") from err


def ingest(
    paths: Iterable[str | os.PathLike[str]], db: str | os.PathLike[str], *, progress: bool = False
) -> IngestReport:
    """Ingest the run logs at `paths` (files or folders) into the database file `db`."""
    files, missing = collect_logs(paths)
    con = connect_for_ingest(db)
    try:
        report = ingest_into(con, files, progress=progress)
    finally:
        con.close()
    report.failed[:0] = missing
    return report


def ingest_into(
    con: duckdb.DuckDBPyConnection, files: list[Path], *, progress: bool = False
) -> IngestReport:
    """Ingest `files` through an open read-write connection (also an in-memory one)."""
    try:
        con.begin()
        create_schema(con)
        con.commit()
    except duckdb.Error as err:
        con.rollback()
        raise DatabaseError(f"cannot create the tables: {duckdb_message(err)}") from err
    known = _Known(con)
    report = IngestReport()
    bar: Iterator[Path] = tqdm(
        files, desc="ingest", unit="file", file=sys.stderr, disable=not progress, leave=False
    )
    for path in bar:
        try:
            _ingest_file(con, path, known, report)
        except LogError as err:
            report.failed.append((path, _without_path(str(err), path)))
        except duckdb.Error as err:
            report.failed.append((path, duckdb_message(err)))
    return report


class _Known:
    """The runs already in the database: by file, by digest and by run id."""

    def __init__(self, con: duckdb.DuckDBPyConnection) -> None:
        rows = con.execute("SELECT run_id, file, digest FROM runs").fetchall()
        self.file_of: dict[str, str] = {run: file for run, file, _ in rows}
        self.run_at: dict[str, str] = {file: run for run, file, _ in rows}
        self.digests: dict[str, str] = {digest: run for run, _, digest in rows}

    def forget(self, run_id: str) -> None:
        file = self.file_of.pop(run_id)
        self.run_at.pop(file, None)
        self.digests = {d: r for d, r in self.digests.items() if r != run_id}

    def add(self, run_id: str, file: str, digest: str) -> None:
        self.file_of[run_id], self.run_at[file], self.digests[digest] = file, run_id, digest


def _ingest_file(
    con: duckdb.DuckDBPyConnection, path: Path, known: _Known, report: IngestReport
) -> None:
    digest, size = file_digest(path)
    file = str(path)
    same = known.digests.get(digest)
    if same is not None:
        old = known.file_of[same]
        if old != file and not Path(old).exists():  # moved: follow it
            con.execute("UPDATE runs SET file = ? WHERE run_id = ?", [file, same])
            known.forget(same)
            known.add(same, file, digest)
        report.unchanged += 1
        return
    run = read_run(path)
    other = known.file_of.get(run.run_id)
    if other is not None and other != file and Path(other).exists():
        raise LogError(
            f"run id {run.run_id} is already in the database from {other}; "
            "a run id names one file: remove or move one of them"
        )
    stale = {r for r in (known.run_at.get(file), other and run.run_id) if r}
    _write(con, run, stale, {"file": file, "digest": digest, "bytes": size})
    for r in stale:
        known.forget(r)
    known.add(run.run_id, file, digest)
    (report.replaced if stale else report.added).append(run.run_id)
    report.events += run.row["events"]


def _write(
    con: duckdb.DuckDBPyConnection, run: RunData, stale: set[str], facts: dict[str, Any]
) -> None:
    """Replace the rows of the `stale` runs by `run`'s, in one transaction."""
    row = {**run.row, **facts, "ingested_at": datetime.now(UTC)}
    names = [name for name, _ in RUNS_COLUMNS]
    con.begin()
    try:
        for old in stale:
            for table in event_tables():
                con.execute(f'DELETE FROM "{table.name}" WHERE run_id = ?', [old])
            con.execute("DELETE FROM runs WHERE run_id = ?", [old])
        con.execute(
            f"INSERT INTO runs ({', '.join(names)}) VALUES ({', '.join('?' for _ in names)})",
            [row[name] for name in names],
        )
        for table in event_tables():
            frame = run.frames.get(table.name)
            if frame is not None:
                con.register("_spice_stage", frame)
                con.execute(_insert_sql(table), [run.run_id])
                con.unregister("_spice_stage")
        con.commit()
    except BaseException:
        con.rollback()
        raise


def _insert_sql(table: EventTable) -> str:
    """INSERT ... SELECT from the staged DataFrame, casting JSON text to its column type."""
    targets = ["run_id", "seq"]
    values = ["?", "seq"]
    for c in table.columns:
        targets.append(f'"{c.name}"')
        if c.kind == "json":
            cast = "" if c.sql_type == "JSON" else f"::{c.sql_type}"
            values.append(f'"{c.name}"::JSON{cast}')
        elif c.kind == "nullable":
            values.append(f'"{c.name}"::{c.sql_type}')
        else:
            values.append(f'"{c.name}"')
    return (
        f'INSERT INTO "{table.name}" ({", ".join(targets)}) '
        f"SELECT {', '.join(values)} FROM _spice_stage"
    )


def _without_path(message: str, path: Path) -> str:
    """A LogError's message without the file name it starts with (the caller names the file)."""
    prefix = f"{path}: "
    return message[len(prefix) :] if message.startswith(prefix) else message
