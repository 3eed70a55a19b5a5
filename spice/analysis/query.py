"""Run one SQL query on a runs database, with a time limit, and fetch its result.

DuckDB has no statement timeout setting: a timer thread calls
`connection.interrupt()` when the limit passes, which makes the running
query raise `duckdb.InterruptException` in the thread that runs it.
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, TypeVar

import duckdb

from spice.analysis.database import DatabaseError, duckdb_message
from spice.errors import UsageError

__all__ = ["Result", "fetch_all", "fetch_rows", "run_query"]

T = TypeVar("T")


@dataclass(frozen=True, slots=True)
class Result:
    """The columns, their DuckDB types and the rows of a query; `more` if rows were left out."""

    columns: list[str]
    types: list[str]
    rows: list[tuple[Any, ...]]
    more: bool = False


def fetch_rows(max_rows: int | None) -> Callable[[duckdb.DuckDBPyConnection], Result]:
    """A fetch for `run_query`: the columns and at most `max_rows` rows (None: all)."""

    def fetch(cursor: duckdb.DuckDBPyConnection) -> Result:
        if cursor.description is None:  # a statement without a result (CHECKPOINT, ...)
            return Result([], [], [])
        columns = [d[0] for d in cursor.description]
        types = [str(d[1]) for d in cursor.description]
        if max_rows is None:
            return Result(columns, types, cursor.fetchall())
        rows = cursor.fetchmany(max_rows + 1)
        return Result(columns, types, rows[:max_rows], len(rows) > max_rows)

    return fetch


fetch_all = fetch_rows(None)


def run_query(
    con: duckdb.DuckDBPyConnection,
    sql: str,
    fetch: Callable[[duckdb.DuckDBPyConnection], T],
    *,
    timeout_s: float | None = 60.0,
) -> T:
    """Run `sql`, then `fetch(cursor)` its result; a failure is a one-line DatabaseError.

    The message is DuckDB's; a query (or its fetch) still running after
    `timeout_s` seconds is interrupted.
    """
    interrupted = threading.Event()

    def stop() -> None:
        interrupted.set()
        con.interrupt()

    timer = None if timeout_s is None else threading.Timer(timeout_s, stop)
    if timer is not None:
        timer.daemon = True
        timer.start()
    try:
        cursor = con.execute(sql)
        if cursor is None:  # DuckDB's answer to no statement at all ("", a comment)
            raise UsageError("the query has no SQL statement in it (empty, or only a comment)")
        return fetch(cursor)
    except duckdb.Error as err:
        if interrupted.is_set():
            raise DatabaseError(
                f"the query was stopped at its time limit of {timeout_s:g} s; "
                "give it more with --timeout S"
            ) from err
        raise DatabaseError(duckdb_message(err)) from err
    finally:
        if timer is not None:
            timer.cancel()
