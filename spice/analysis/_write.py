"""Writing runs: the old rows of a run out and the new ones in, in one transaction.

Runs are written in batches: one transaction and one columnar insert per
event table for several runs, because each insert costs milliseconds however
few its rows, and a run has two dozen tables. A batch that fails is rolled
back and its runs written one by one, so one bad run fails alone.
"""

from __future__ import annotations

from dataclasses import dataclass
from datetime import UTC, datetime
from typing import Any

import duckdb

from spice.analysis._runfile import RunData, stack
from spice.analysis.schema import RUNS_COLUMNS, EventTable, event_tables

__all__ = ["Pending", "write_runs"]

_STAGE = "_spice_stage"


@dataclass(frozen=True)
class Pending:
    """A run to write, the runs whose rows it replaces, and its file's facts."""

    run: RunData
    stale: frozenset[str]
    facts: dict[str, Any]
    """`file`, `digest` and `bytes` of the `runs` row."""


def write_runs(con: duckdb.DuckDBPyConnection, batch: list[Pending]) -> None:
    """Replace the rows of every stale run by the batch's runs, in one transaction."""
    names = [name for name, _ in RUNS_COLUMNS]
    now = datetime.now(UTC)
    con.begin()
    try:
        for old in {run for pending in batch for run in pending.stale}:
            for table in event_tables():
                con.execute(f'DELETE FROM "{table.name}" WHERE run_id = ?', [old])
            con.execute("DELETE FROM runs WHERE run_id = ?", [old])
        rows = [{**p.run.row, **p.facts, "ingested_at": now} for p in batch]
        con.executemany(
            f"INSERT INTO runs ({', '.join(names)}) VALUES ({', '.join('?' for _ in names)})",
            [[row[name] for name in names] for row in rows],
        )
        runs = [p.run for p in batch]
        for table in event_tables():
            frame = stack(runs, table.name)
            if frame is not None:
                con.register(_STAGE, frame)
                con.execute(_insert_sql(table))
                con.unregister(_STAGE)
        con.commit()
    except BaseException:
        con.rollback()
        raise


def _insert_sql(table: EventTable) -> str:
    """INSERT ... SELECT from the staged DataFrame, casting JSON text to its column type."""
    targets = ["run_id", "seq"]
    values = ["run_id", "seq"]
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
        f"SELECT {', '.join(values)} FROM {_STAGE}"
    )
