"""What two campaigns of the same plan must share: the logs apart from their wall-clock
metadata, and the databases apart from columns that are wall clock or location."""

from __future__ import annotations

import hashlib
from pathlib import Path
from typing import Any

import duckdb

from spice.log import LogReader

#: The metadata fields that hold wall-clock time (`spice.runtime.simulation.simulate`).
WALL_CLOCK = {"spice.run": "created_at", "spice.run.end": "wall_s"}


def log_identity(path: Path) -> tuple[int, str, dict[str, dict[str, str]]]:
    """A log's size, the SHA-256 of its bytes outside its metadata records, and its
    metadata without the wall-clock fields: equal for two logs that are byte for byte
    the same except for those fields' values (both are fixed width)."""
    data = path.read_bytes()
    with LogReader(path) as reader:
        spans = sorted((m.offset, m.offset + m.length) for m in reader._metadata_indexes)
        metadata = reader.metadata()
    outside = hashlib.sha256()
    at = 0
    for lo, hi in spans:
        outside.update(data[at:lo])
        at = hi
    outside.update(data[at:])
    for name, wall_field in WALL_CLOCK.items():
        assert wall_field in metadata[name], f"{path}: no {name}.{wall_field}"
        metadata[name] = {k: v for k, v in metadata[name].items() if k != wall_field}
    return len(data), outside.hexdigest(), metadata


def log_identities(folder: Path) -> dict[str, tuple[int, str, dict[str, dict[str, str]]]]:
    """`log_identity` of every log in `folder`, by file name."""
    return {p.name: log_identity(p) for p in sorted(folder.glob("*.mcap"))}


#: Columns that differ between two ingests of the same runs by nature: `file` is where the
#: log is, `created_at` when it was recorded and `ingested_at` when it was loaded (wall
#: clock), and `digest` hashes the file's bytes, wall-clock metadata included (the logs'
#: other bytes are compared by `log_identity` instead).
NOT_COMPARED = {("runs", c) for c in ("file", "digest", "created_at", "ingested_at")}


def database_rows(db: Path) -> dict[str, list[tuple[Any, ...]]]:
    """Every row of every table and view, compared columns only, in a total order.

    On one thread: DuckDB's parallel aggregation adds floats in whatever order its
    threads finish, so a view such as `run_metrics` can differ in the last bit from
    one query to the next on the very same database.
    """
    with duckdb.connect(str(db), read_only=True) as con:
        con.execute("SET threads = 1")
        names = [
            row[0]
            for row in con.execute(
                "SELECT table_name FROM duckdb_tables() WHERE schema_name = 'main' UNION ALL "
                "SELECT view_name FROM duckdb_views() WHERE NOT internal AND schema_name = 'main'"
            ).fetchall()
        ]
        rows = {}
        for name in sorted(names):
            columns = [
                c
                for (c,) in con.execute(
                    "SELECT column_name FROM duckdb_columns() WHERE table_name = ? "
                    "AND schema_name = 'main' ORDER BY column_index",
                    [name],
                ).fetchall()
                if (name, c) not in NOT_COMPARED
            ]
            select = ", ".join(f'"{c}"' for c in columns)
            rows[name] = con.execute(f'SELECT {select} FROM "{name}" ORDER BY ALL').fetchall()
    return rows
