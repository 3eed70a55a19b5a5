"""The runs a report is made of: where they come from, which factors vary, their metrics.

A report reads a runs database (`spice ingest`, `spice campaign`). Its source
is a campaign folder (its `runs.duckdb`), a `.duckdb` file, or a folder of
`.mcap` logs, which is ingested into an in-memory database first so the
source folder is never written to.

Factors are columns of the `runs` table (and `origin`: `real` for runs
imported from a recording, else `sim`), keyed by name, never by their levels:
a factor is any candidate whose value differs between runs. One whose levels
follow from the factors before it (`queues` from `strategy`) is not a factor
of its own and is named in `Dataset.dropped`. `duration_s` is a setting of
simulated runs only: a real run has no level of it (None), as a recording's
length is not chosen and differs in every one (each would be a group of its
own). Text factors are compared pair by pair (the report's tables A.1-A.3);
numeric ones (carriers) across all their levels at once (table A.4).

Metrics are numeric columns of `run_metrics_over(last_s)` (the SQL view of
`spice/analysis/views/run_metrics.sql`, the report's 5.2.1 definitions).
"""

from __future__ import annotations

import math
import os
import sys
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import duckdb

from spice.analysis.database import DatabaseError, connect_for_queries, duckdb_message
from spice.errors import SpiceError

__all__ = [
    "DEFAULT_METRICS",
    "Dataset",
    "Factor",
    "ReportError",
    "Run",
    "load_dataset",
    "open_source",
]

#: The report's five metrics (section 5.2.1, figures 5.2-5.6), in its order.
DEFAULT_METRICS = (
    "tasks_completed",
    "mean_task_time_s",
    "mean_cycle_time_s",
    "mean_occupancy_pct",
    "mean_enqueued_time_s",
)

#: Candidate factors, most important first: (name, SQL over `runs AS r`).
CANDIDATES: tuple[tuple[str, str], ...] = (
    ("strategy", "r.strategy"),
    ("carriers", "r.carriers"),
    ("origin", "CASE WHEN r.imported_from IS NULL THEN 'sim' ELSE 'real' END"),
    ("allocator", "r.allocator"),
    ("priority", "json_extract_string(r.config, '$.priority')"),
    # Logs made before profiles existed ran what `ideal` is.
    ("profile", "coalesce(json_extract_string(r.config, '$.profile'), 'ideal')"),
    ("queues", "r.queues"),
    ("scenario", "r.scenario"),
    ("floor", "r.floor"),
    ("duration_s", "r.duration_s"),
)
#: Candidates that are settings of simulated runs only: None for a real run.
_SIM_ONLY = frozenset({"duration_s", "profile"})

_NUMERIC = ("BIGINT", "INTEGER", "DOUBLE", "FLOAT", "HUGEINT", "SMALLINT", "DECIMAL", "REAL")
DB_NAME = "runs.duckdb"


class ReportError(SpiceError):
    """A report's source or options cannot make a report."""


Level = str | int | float | None


@dataclass(frozen=True)
class Factor:
    """A column whose value varies between runs, and its levels in order."""

    name: str
    levels: tuple[Level, ...]
    numeric: bool
    """Numeric factors are compared across all levels (ANOVA), text ones pairwise."""


@dataclass(frozen=True)
class Run:
    """One run: its id, log file, factor levels, metric values and metrics window."""

    run_id: str
    file: str
    digest: str
    levels: dict[str, Level]
    metrics: dict[str, float | None]
    window_ns: tuple[int, int]
    scenario: str | None
    strategy: str | None = None
    """The run's strategy (a factor or not): which error categories apply to it."""
    seed: int | None = None
    config: str | None = None
    """The run's `RunConfig` as the runs table holds it (canonical JSON), if any."""
    setup: dict[str, Any] = field(default_factory=dict)
    """How it was started and run, as its events record it (`document_protocol`)."""


@dataclass
class Dataset:
    """Everything a report is computed from."""

    source: str
    kind: str
    """`campaign`, `database` or `logs`."""
    last_s: float | None
    metrics: tuple[str, ...]
    factors: tuple[Factor, ...]
    runs: list[Run]
    constant: dict[str, Level] = field(default_factory=dict)
    """Candidate factors with one value in every run."""
    dropped: dict[str, str] = field(default_factory=dict)
    """Candidates that vary but follow from earlier factors: name -> which."""
    durations_s: tuple[float, ...] = ()


def open_source(source: str | os.PathLike[str], *, progress: bool = False) -> tuple[Any, str]:
    """A read connection to the runs of `source` and its kind; ReportError if it has none."""
    path = Path(source)
    if not path.exists():
        raise ReportError(f"{path}: no such campaign folder, database or folder of runs")
    if path.is_dir() and (path / DB_NAME).is_file():
        return _query(path / DB_NAME), "campaign"
    if path.is_file():
        if path.suffix != ".duckdb":
            raise ReportError(
                f"{path}: expected a campaign folder, a .duckdb database or a folder of .mcap runs"
            )
        return _query(path), "database"
    return _ingest_folder(path, progress), "logs"


def _query(db: Path) -> Any:
    try:
        # One thread: DuckDB's parallel aggregates sum floats in whatever order the
        # threads finish (run_metrics' avg over workstations differs in its last bits).
        return connect_for_queries(db, threads=1)
    except DatabaseError as err:
        raise ReportError(str(err)) from err


def _ingest_folder(folder: Path, progress: bool) -> Any:
    from spice.analysis.ingest import collect_logs, ingest_into

    files, _ = collect_logs([folder])
    if not files:
        raise ReportError(f"{folder}: a folder without {DB_NAME} or .mcap runs")
    con = duckdb.connect(":memory:")
    report = ingest_into(con, files, progress=progress)
    con.execute("SET threads = 1")  # the same sums in the same order every time
    for bad, why in report.failed:
        print(f"spice: skipped {bad}: {why}", file=sys.stderr)
    if not report.ok:
        raise ReportError(f"{folder}: none of its {len(files)} .mcap files could be ingested")
    return con


def metric_columns(con: Any) -> dict[str, str]:
    """The columns of `run_metrics` and their DuckDB types."""
    rows = _fetch(con, "SELECT column_name, column_type FROM (DESCRIBE run_metrics)")
    return {name: sql_type for name, sql_type in rows}


def load_dataset(
    con: Any,
    source: str,
    kind: str,
    metrics: Sequence[str] = (),
    last_s: float | None = 600.0,
) -> Dataset:
    """The runs of an open database with the report's metrics plus `metrics`."""
    tables = {row[0] for row in _fetch(con, "SELECT table_name FROM duckdb_tables()")}
    views = {row[0] for row in _fetch(con, "SELECT view_name FROM duckdb_views()")}
    if "runs" not in tables or "run_metrics" not in views:
        raise ReportError(f"{source}: not a runs database (no runs table or run_metrics view)")
    numeric = {n for n, t in metric_columns(con).items() if t.startswith(_NUMERIC)}
    wanted = list(dict.fromkeys([*DEFAULT_METRICS, *metrics]))
    unknown = [m for m in wanted if m not in numeric]
    if unknown:
        raise ReportError(
            f"--metric {unknown[0]}: not a numeric column of run_metrics; "
            f"expected one of {', '.join(sorted(numeric))}"
        )
    candidates = _candidates(con)
    rows = _rows(con, candidates, wanted, last_s)
    if not rows:
        raise ReportError(f"{source}: the database has no runs; ingest some with spice ingest")
    factors, constant, dropped = _factors(rows, candidates, con)
    runs = [
        Run(
            run_id=row["run_id"],
            file=row["file"],
            digest=row["digest"],
            levels={f.name: row[f"f_{f.name}"] for f in factors},
            metrics={m: _finite(row[f"m_{m}"]) for m in wanted},
            window_ns=(int(row["start_ns"]), int(row["end_ns"])),
            scenario=row["scenario_name"],
            strategy=row.get("f_strategy"),
            seed=row["seed"],
            config=row["config"],
        )
        for row in rows
    ]
    durations = sorted({float(r["duration_s"]) for r in rows if r["duration_s"] is not None})
    return Dataset(
        source, kind, last_s, tuple(wanted), factors, runs, constant, dropped, tuple(durations)
    )


def _candidates(con: Any) -> list[tuple[str, str]]:
    columns = {row[0] for row in _fetch(con, "SELECT column_name FROM (DESCRIBE runs)")}
    real: str | None = "r.origin = 'real'" if "origin" in columns else "r.imported_from IS NOT NULL"
    real = real if {"origin", "imported_from"} & columns else None
    out = []
    for name, sql in CANDIDATES:
        derived = name == "origin" and "imported_from" in columns
        derived |= "json_extract" in sql and "config" in columns
        if name in _SIM_ONLY and name in columns and real is not None:
            out.append((name, f"CASE WHEN {real} THEN NULL ELSE r.{name} END"))
        elif name in columns:  # a real column (a future `origin`) wins over a derivation
            out.append((name, f"r.{name}"))
        elif derived and name in _SIM_ONLY and real is not None:
            out.append((name, f"CASE WHEN {real} THEN NULL ELSE {sql} END"))
        elif derived or (sql.startswith("r.") and sql[2:] in columns):
            out.append((name, sql))
    return out


def _rows(
    con: Any, candidates: list[tuple[str, str]], metrics: list[str], last_s: float | None
) -> list[dict[str, Any]]:
    last = "NULL" if last_s is None else repr(float(last_s))
    select = [f'{sql} AS "f_{name}"' for name, sql in candidates]
    select += [f'm."{m}" AS "m_{m}"' for m in metrics]
    sql = (
        "SELECT r.run_id, r.file, r.digest, r.duration_s, r.seed, r.config::VARCHAR AS config, "
        "w.start_ns, w.end_ns, "
        "coalesce(json_extract_string(r.config, '$.scenario'), r.scenario) AS scenario_name, "
        f"{', '.join(select)} FROM runs AS r "
        f"JOIN run_metrics_over({last}) AS m USING (run_id) "
        f"JOIN run_window({last}) AS w USING (run_id) ORDER BY r.run_id"
    )
    cursor = _execute(con, sql)
    names = [d[0] for d in cursor.description]
    return [dict(zip(names, row, strict=True)) for row in cursor.fetchall()]


def _factors(
    rows: list[dict[str, Any]], candidates: list[tuple[str, str]], con: Any
) -> tuple[tuple[Factor, ...], dict[str, Level], dict[str, str]]:
    types = {
        name: str(t)
        for name, t in _fetch(con, "SELECT column_name, column_type FROM (DESCRIBE runs)")
    }
    kept: list[Factor] = []
    constant: dict[str, Level] = {}
    dropped: dict[str, str] = {}
    for name, _ in candidates:
        key = f"f_{name}"
        levels = sorted({row[key] for row in rows}, key=level_key)
        if len(levels) == 1:
            constant[name] = levels[0]
            continue
        determined_by = _determined_by(rows, [f.name for f in kept], name)
        if determined_by is not None:
            dropped[name] = ", ".join(determined_by)
            continue
        numeric = types.get(name, "VARCHAR").startswith(_NUMERIC)
        kept.append(Factor(name, tuple(levels), numeric))
    return tuple(kept), constant, dropped


def _determined_by(rows: list[dict[str, Any]], kept: list[str], name: str) -> list[str] | None:
    """The fewest leading factors of `kept` whose levels fix `name`'s level, or None."""
    for k in range(1, len(kept) + 1):
        keys = [f"f_{n}" for n in kept[:k]]
        seen: dict[tuple[Any, ...], Any] = {}
        if all(seen.setdefault(tuple(r[c] for c in keys), r[f"f_{name}"]) == r[f"f_{name}"]
               for r in rows):  # fmt: skip
            return kept[:k]
    return None


def level_key(level: Level) -> tuple[int, float, str]:
    """Sort key of levels: numbers ascending, then text, then missing values."""
    if level is None:
        return (2, 0.0, "")
    if isinstance(level, int | float):
        return (0, float(level), "")
    return (1, 0.0, str(level))


def _finite(value: Any) -> float | None:
    """A metric value as a Python number (integers stay integers); None if not finite."""
    if value is None or isinstance(value, bool):
        return None
    if isinstance(value, int):
        return value
    number = float(value)
    return number if math.isfinite(number) else None


def _execute(con: Any, sql: str) -> Any:
    try:
        return con.execute(sql)
    except duckdb.Error as err:
        raise ReportError(f"reading the runs database: {duckdb_message(err)}") from err


def _fetch(con: Any, sql: str) -> list[tuple[Any, ...]]:
    rows: list[tuple[Any, ...]] = _execute(con, sql).fetchall()
    return rows
