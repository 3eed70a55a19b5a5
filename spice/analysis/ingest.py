"""Ingest run logs into a DuckDB database: a `runs` table, one table per event type, views.

Identity: a run is its `run_id` and lives in one file. A file is known by the
SHA-256 of its bytes (its digest): the same bytes are skipped without being
read, so a second ingest of a folder costs one hash per file; any change to
the file (one more chunk of a run still being written, a rewrite, a
truncation) changes the digest and the run's rows are replaced. The digest
covers the whole file, wall-clock metadata included: a rerun of the same
config is a changed file and replaces the earlier rows, which hold the same
decisions.

A run is replaced in one transaction (delete its old rows, insert the new
ones), so a crash or a failure leaves the database with the old run or the
new one, never a mix. Rows go in with one columnar scan of a pandas
DataFrame per event table for a batch of runs, never row by row
(`spice.analysis._write`).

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
from pathlib import Path

import duckdb

from spice.analysis._runfile import read_run
from spice.analysis._write import Pending, write_runs
from spice.analysis.database import (
    DatabaseError,
    connect_for_ingest,
    create_schema,
    duckdb_message,
)
from spice.errors import LogError
from spice.progress import progress as progress_bar

__all__ = ["IngestReport", "collect_logs", "file_digest", "ingest_into", "ingest_runs"]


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


def ingest_runs(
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
    batch: list[Pending] = []
    bar: Iterator[Path] = progress_bar(
        files, desc="ingest", unit="file", file=sys.stderr, disable=not progress, leave=False
    )
    for path in bar:
        try:
            pending = _plan(con, path, known, report)
        except (LogError, duckdb.Error) as err:
            report.failed.append((path, _reason(err, path)))
            continue
        if pending is not None:
            batch.append(pending)
            if sum(p.run.row["events"] for p in batch) >= BATCH_EVENTS:
                _flush(con, batch, known, report)
                batch = []
    _flush(con, batch, known, report)
    return report


#: Events per write: about a dozen ten-minute runs of 5 carriers.
BATCH_EVENTS = 500_000


class _Known:
    """The runs in the database, by file, digest and run id, including those being written."""

    def __init__(self, con: duckdb.DuckDBPyConnection) -> None:
        self.reload(con)

    def reload(self, con: duckdb.DuckDBPyConnection) -> None:
        """Read what is in the database now."""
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


def _plan(
    con: duckdb.DuckDBPyConnection, path: Path, known: _Known, report: IngestReport
) -> Pending | None:
    """What to do with one file: nothing (unchanged), or a run to write; LogError if refused."""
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
        return None
    run = read_run(path)
    other = known.file_of.get(run.run_id)
    if other is not None and other != file and Path(other).exists():
        raise LogError(
            f"run id {run.run_id} is already in the database from {other}; "
            "a run id names one file: remove or move one of them"
        )
    stale = set()
    previous = known.run_at.get(file)  # the run this file held before it changed
    if previous is not None:
        stale.add(previous)
    if other is not None:  # the run, from this file or from one that is gone
        stale.add(run.run_id)
    for old_run in stale:
        known.forget(old_run)
    known.add(run.run_id, file, digest)
    facts = {"file": file, "digest": digest, "bytes": size}
    return Pending(run, frozenset(stale), facts)


def _flush(
    con: duckdb.DuckDBPyConnection, batch: list[Pending], known: _Known, report: IngestReport
) -> None:
    """Write a batch; if it fails, each of its runs alone, so only a bad run fails."""
    if not batch:
        return
    try:
        write_runs(con, batch)
        done = batch
    except duckdb.Error:
        done = []
        for pending in batch:
            try:
                write_runs(con, [pending])
                done.append(pending)
            except duckdb.Error as err:
                report.failed.append((Path(pending.facts["file"]), duckdb_message(err)))
        known.reload(con)  # the batch was judged as if all of it would be written
    for pending in done:
        (report.replaced if pending.stale else report.added).append(pending.run.run_id)
        report.events += pending.run.row["events"]


def _reason(err: Exception, path: Path) -> str:
    """A failure's message without the file name it may start with (the caller names it)."""
    message = duckdb_message(err) if isinstance(err, duckdb.Error) else str(err)
    prefix = f"{path}: "
    return message[len(prefix) :] if message.startswith(prefix) else message
