"""A runs database in a notebook: SQL to DataFrames, with the limits of `spice sql`.

`spice.connect(db)` opens the database the way `spice sql` does by default:
read-only, without access to files, network or extensions, its settings locked,
2 GB of memory; each query is stopped after 60 s. While it is open, `spice ingest`
into the same file fails at once (DuckDB allows one writer or many readers):
`close()` it, or use it in a `with` block.
"""

from __future__ import annotations

import os
from pathlib import Path
from types import TracebackType
from typing import Any

import pandas as pd  # type: ignore[import-untyped]  # no stubs installed

from spice.errors import UsageError

__all__ = ["Database", "connect"]


class Database:
    """A read-only connection to a runs database made by `spice ingest`; see `connect`."""

    def __init__(
        self, db: str | os.PathLike[str], *, timeout_s: float = 60.0, memory_limit: str = "2GB"
    ) -> None:
        from spice.analysis.database import connect_for_queries

        if not timeout_s > 0:
            raise UsageError(f"timeout_s={timeout_s!r}: expected seconds above 0")
        self.path = Path(db)
        self.timeout_s = timeout_s
        self._con: Any = connect_for_queries(db, memory_limit=memory_limit)

    def __repr__(self) -> str:
        state = "closed" if self._con is None else "read-only"
        return f"<spice.Database {str(self.path)!r} ({state})>"

    def sql(self, query: str) -> pd.DataFrame:
        """The result of one SQL query (DuckDB dialect) as a DataFrame; a DatabaseError for SQL
        DuckDB refuses, with its message on one line."""
        from spice.analysis.query import run_query

        if self._con is None:
            raise UsageError(f"{self.path}: the database is closed; spice.connect it again")

        def frame(cursor: Any) -> pd.DataFrame:
            if cursor.description is None:  # a statement without a result (CHECKPOINT, ...)
                return pd.DataFrame()
            return cursor.df()

        return run_query(self._con, query, frame, timeout_s=self.timeout_s)

    def tables(self) -> list[str]:
        """The tables and views of the database, by name."""
        names = self.sql("SELECT table_name FROM information_schema.tables ORDER BY table_name")
        return list(names["table_name"])

    def close(self) -> None:
        """Let the file go (an ingest can write it again); a second close does nothing."""
        if self._con is not None:
            self._con.close()
            self._con = None

    def __enter__(self) -> Database:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()


def connect(db: str | os.PathLike[str], *, timeout_s: float = 60.0) -> Database:
    """Open the runs database `db` read-only for SQL (`Database.sql`); a DatabaseError now if it
    is missing or not a DuckDB database."""
    return Database(db, timeout_s=timeout_s)
