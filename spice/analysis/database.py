"""Opening a runs database: for ingest (alone, read-write) or for queries (read-only, locked).

DuckDB lets one process write a database file or any number of processes read
it, never both: ingest fails at once, before it changes anything, while a
reader has the file open, and a reader fails while ingest runs.

A query connection is opened read-only with external access disabled (no
files, no network, no extensions loaded from disk) and the configuration
locked, so a query cannot `SET` its way out; `allow_write` lifts only the
read-only part.
"""

from __future__ import annotations

import os
import re
from pathlib import Path

import duckdb

from spice.analysis.schema import event_tables, runs_ddl, upgrade_runs
from spice.errors import SpiceError

__all__ = [
    "VIEWS",
    "DatabaseError",
    "connect_for_ingest",
    "connect_for_queries",
    "create_schema",
    "duckdb_message",
    "views_dir",
]

#: The views ingest creates, in this order (later ones use earlier ones);
#: other `.sql` files in the views folder follow in name order.
VIEWS = ("task_times", "cycles", "occupancy", "enqueued", "contacts", "errors", "run_metrics")


class DatabaseError(SpiceError):
    """A runs database could not be opened, written or queried."""


def duckdb_message(err: BaseException) -> str:
    """DuckDB's message on one line, without the `LINE 1: ...` excerpt and its caret."""
    lines = []
    for line in str(err).splitlines():
        if line.startswith("LINE "):
            break
        if line.strip():
            lines.append(line.strip())
    return " ".join(lines) or type(err).__name__


def connect_for_ingest(db: str | os.PathLike[str]) -> duckdb.DuckDBPyConnection:
    """A read-write connection to `db` (created if missing), or a one-line DatabaseError."""
    path = Path(db)
    if path.parent != Path() and not path.parent.is_dir():
        raise DatabaseError(f"{path}: the folder {path.parent} does not exist")
    try:
        return duckdb.connect(str(path), config={"autoinstall_known_extensions": False})
    except duckdb.IOException as err:
        raise DatabaseError(_open_failure(path, err, "ingest")) from err
    except duckdb.Error as err:
        raise DatabaseError(f"{path}: cannot open: {duckdb_message(err)}") from err


def connect_for_queries(
    db: str | os.PathLike[str],
    *,
    allow_write: bool = False,
    memory_limit: str = "2GB",
    threads: int | None = None,
) -> duckdb.DuckDBPyConnection:
    """A locked-down connection to an existing database; see the module docstring."""
    path = Path(db)
    if not path.is_file():
        raise DatabaseError(
            f"{path}: no such database; make one with `spice ingest RUNS --db {db}`"
        )
    config: dict[str, str | bool | int | float | list[str]] = {
        "enable_external_access": False,
        "autoload_known_extensions": False,
        "autoinstall_known_extensions": False,
        "allow_community_extensions": False,
        "memory_limit": memory_limit,
        "lock_configuration": True,
    }
    if threads is not None:
        config["threads"] = threads
    try:
        return duckdb.connect(str(path), read_only=not allow_write, config=config)
    except duckdb.IOException as err:
        raise DatabaseError(_open_failure(path, err, "query")) from err
    except duckdb.Error as err:
        raise DatabaseError(f"{path}: cannot open: {duckdb_message(err)}") from err


def _open_failure(path: Path, err: duckdb.Error, purpose: str) -> str:
    message = duckdb_message(err)
    held = re.search(r"Conflicting lock is held in (.*?) \(PID (\d+)\)", message)
    if held is not None:
        if purpose == "ingest":
            fix = "close the readers (spice sql, notebooks) and ingest again"
        else:
            fix = "wait for the ingest to finish and query again"
        return (
            f"{path}: the database is in use by process {held[2]} ({held[1]}); "
            f"{purpose} needs it alone or read-only: {fix}"
        )
    if "not a valid DuckDB database" in message:
        return f"{path}: not a DuckDB database; give a new file name or a database made by ingest"
    return f"{path}: cannot open: {message}"


def views_dir() -> Path:
    """The folder of the shipped views, `spice/analysis/views` (package data, so wheels have it)."""
    return Path(__file__).resolve().parent / "views"


def create_schema(con: duckdb.DuckDBPyConnection, views: Path | None = None) -> None:
    """Create the runs table, every event table and the views; check older tables still fit."""
    con.execute(runs_ddl())
    upgrade_runs(con)
    expected = {t.name: t for t in event_tables()}
    found: dict[str, list[tuple[str, str]]] = {}
    for table, column, sql_type in con.execute(
        "SELECT table_name, column_name, data_type FROM information_schema.columns "
        "WHERE table_schema = 'main' ORDER BY table_name, ordinal_position"
    ).fetchall():
        found.setdefault(table, []).append((column, sql_type))
    for name, table in expected.items():
        if name not in found:
            con.execute(table.ddl())
            continue
        want = [("run_id", "VARCHAR"), ("seq", "BIGINT")]
        want += [(c.name, c.sql_type) for c in table.columns]
        if [c for c, _ in found[name]] != [c for c, _ in want]:
            raise DatabaseError(
                f"table {name} has columns {', '.join(c for c, _ in found[name])} but this "
                f"version of SPICE writes {', '.join(c for c, _ in want)}; "
                "ingest into a new database file"
            )
    create_views(con, views or views_dir())


def create_views(con: duckdb.DuckDBPyConnection, folder: Path) -> None:
    """Run the `.sql` files of `folder`: `VIEWS` in order, then any others by name."""
    files = {p.stem: p for p in folder.glob("*.sql")}
    missing = [v for v in VIEWS if v not in files]
    if missing:
        raise DatabaseError(
            f"{folder}: missing view files {', '.join(m + '.sql' for m in missing)}"
        )
    order = [*VIEWS, *sorted(set(files) - set(VIEWS))]
    for name in order:
        try:
            con.execute(files[name].read_text(encoding="utf-8"))
        except duckdb.Error as err:
            raise DatabaseError(f"{files[name]}: {duckdb_message(err)}") from err
