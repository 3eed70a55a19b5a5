"""One run log as columns: its `runs` row and the column arrays of each event table.

The events are read once, in log order, and sorted into one bucket per type;
each bucket becomes one numpy array per field (numbers, Python strings, JSON
text for lists and structs). `stack` joins the columns of several runs into
one DataFrame per table, so DuckDB loads a batch of runs with one columnar
scan per table.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from datetime import datetime
from operator import attrgetter
from pathlib import Path
from typing import Any

import msgspec
import numpy as np
import pandas as pd  # type: ignore[import-untyped]  # no stubs installed
from numpy.typing import NDArray

from spice.analysis.schema import Column, EventTable, event_tables
from spice.errors import LogError
from spice.events import Event, RunStarted
from spice.log import RUN, LogReader, RunMetadata

__all__ = ["Columns", "RunData", "read_run", "stack"]

#: The metadata record of a run (written by `spice.runtime.simulation`).

#: One table's columns of one run: `seq` and one numpy array per event column.
Columns = dict[str, NDArray[Any]]

_DTYPES = {"int": np.int64, "float": np.float64, "bool": np.bool_}
_encode = msgspec.json.Encoder().encode


@dataclass
class RunData:
    """What ingest stores of one run log."""

    run_id: str
    row: dict[str, Any]
    """The `runs` columns read from the file (not file, digest, bytes, ingested_at)."""
    columns: dict[str, Columns] = field(default_factory=dict)
    """Table name -> its columns, for the tables the run has events in."""


def read_run(path: str | os.PathLike[str]) -> RunData:
    """Read a run log (closed or truncated) into its `runs` row and its event columns."""
    with LogReader(path) as log:
        buckets: dict[type[Event], tuple[list[int], list[Event]]] = {}
        started: RunStarted | None = None
        seq = -1
        for seq, event in enumerate(log.events()):
            bucket = buckets.get(type(event))
            if bucket is None:
                bucket = buckets[type(event)] = ([], [])
            bucket[0].append(seq)
            bucket[1].append(event)
            if started is None and isinstance(event, RunStarted):
                started = event
        meta = log.run_metadata()
        span = log.time_range() or (0, 0)
        report = log.report
        row = _run_row(Path(path), meta, started)
        row.update(
            clean=report.clean,
            end_reason=report.end_reason,
            first_ns=span[0],
            last_ns=span[1],
            events=seq + 1,
            unknown=sum(report.unknown.values()),
            unreadable=sum(report.unreadable.values()),
        )
    columns = {}
    for table in event_tables():
        bucket = buckets.get(table.event_type)
        if bucket is not None:
            columns[table.name] = _columns(table, *bucket)
    return RunData(row["run_id"], row, columns)


def stack(runs: list[RunData], table: str) -> pd.DataFrame | None:
    """One DataFrame of a table's rows of several runs, with their `run_id`; None if no rows."""
    parts = [(run.run_id, run.columns[table]) for run in runs if table in run.columns]
    if not parts:
        return None
    data = {"run_id": np.concatenate([np.full(len(c["seq"]), r, object) for r, c in parts])}
    for name in parts[0][1]:
        data[name] = np.concatenate([c[name] for _, c in parts])
    return pd.DataFrame(data, copy=False)


def _columns(table: EventTable, seqs: list[int], events: list[Event]) -> Columns:
    data: Columns = {"seq": np.array(seqs, dtype=np.int64)}
    for column in table.columns:
        data[column.name] = _values(column, list(map(attrgetter(column.field), events)))
    return data


def _values(column: Column, values: list[Any]) -> NDArray[Any]:
    dtype = _DTYPES.get(column.kind)
    if dtype is not None:
        try:
            return np.array(values, dtype=dtype)
        except OverflowError as err:  # an int beyond BIGINT: say which column
            raise LogError(f"{column.name}: a value does not fit in 64 bits: {err}") from err
    if column.kind == "json":
        return np.array([None if v is None else _encode(v).decode() for v in values], object)
    return np.array(values, dtype=object)


def _run_row(path: Path, meta: RunMetadata, started: RunStarted | None) -> dict[str, Any]:
    """The run's facts: the `spice.run` metadata first, else its `RunStarted`."""
    run_id = meta.run_id or (started.run_id if started is not None else "")
    if not run_id:
        raise LogError(
            f"{path}: no run id: the file has neither a {RUN!r} metadata record "
            "nor a /run/started event"
        )

    def text(key: str) -> str | None:
        value = getattr(meta, key, None)
        if value is None and started is not None:
            value = getattr(started, key, None)
        return None if value is None else str(value)

    def number(key: str) -> Any:
        value = getattr(meta, key)
        return getattr(started, key, None) if value is None else value

    duration = meta.duration_s
    if duration is None and started is not None:
        duration = started.duration_ns / 1e9
    return {
        "run_id": run_id,
        "scenario": text("scenario"),
        "floor": text("floor"),
        "strategy": text("strategy"),
        "queues": text("queues"),
        "allocator": text("allocator"),
        "carriers": number("carriers"),
        "seed": number("seed"),
        "duration_s": duration,
        "parent_run": meta.parent_run or None,
        "fork_ns": meta.fork_ns,
        "imported_from": meta.imported_from or None,
        "origin": meta.run_origin(path),
        "inputs": None if meta.inputs is None else list(meta.inputs),
        "config": _json_text(text("config")),
        "profile": _json_text(meta.profile_params),
        "created_at": _timestamp(meta.created_at),
    }


def _json_text(value: str | None) -> str | None:
    """The config as JSON text; a config that is not JSON is kept as a JSON string."""
    if value is None:
        return None
    try:
        msgspec.json.decode(value)
    except msgspec.DecodeError:
        return _encode(value).decode()
    return value


def _timestamp(value: str | None) -> datetime | None:
    if not value:
        return None
    try:
        return datetime.fromisoformat(value)
    except ValueError:
        return None  # a wall-clock note, not worth refusing a run for
