"""Export runs as Parquet, hive-partitioned by strategy and carriers, for any other engine.

The runs are ingested into an in-memory database (the same tables as
`spice ingest` makes) and each table is written with DuckDB's
`COPY ... (FORMAT parquet, PARTITION_BY (strategy, carriers))`: the files of
a table are `DIR/<table>/strategy=<s>/carriers=<n>/*.parquet`. The event tables
get the two partition columns from their run; readers recover them from the
folder names (`read_parquet('DIR/fleet_pose/**/*.parquet', hive_partitioning = true)`).
"""

from __future__ import annotations

import os
import shutil
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path

import duckdb

from spice.analysis.database import DatabaseError, duckdb_message
from spice.analysis.ingest import IngestReport, collect_logs, ingest_into
from spice.analysis.schema import event_tables

__all__ = ["ExportReport", "export_parquet", "write_parquet_tables"]

PARTITIONS = ("strategy", "carriers")


@dataclass
class ExportReport:
    """What an export read and wrote."""

    ingest: IngestReport
    tables: dict[str, int] = field(default_factory=dict)
    """Rows written per table; tables without rows are not written."""


def export_parquet(
    paths: Iterable[str | os.PathLike[str]],
    folder: str | os.PathLike[str],
    *,
    overwrite: bool = False,
    progress: bool = False,
) -> ExportReport:
    """Read the run logs at `paths` and write their tables as Parquet under `folder`."""
    files, missing = collect_logs(paths)
    con = duckdb.connect(config={"autoinstall_known_extensions": False})
    try:
        report = ingest_into(con, files, progress=progress)
        report.failed[:0] = missing
        if not report.ok:
            return ExportReport(report)
        tables = write_parquet_tables(con, Path(folder), overwrite=overwrite)
    finally:
        con.close()
    return ExportReport(report, tables)


def write_parquet_tables(
    con: duckdb.DuckDBPyConnection, folder: Path, *, overwrite: bool = False
) -> dict[str, int]:
    """Write `runs` and every event table with rows as partitioned Parquet under `folder`."""
    names = ["runs", *(t.name for t in event_tables())]
    existing = [n for n in names if (folder / n).exists()]
    if existing and not overwrite:
        raise DatabaseError(
            f"{folder}: already has {', '.join(existing)}; give an empty folder, "
            "or --force to replace them"
        )
    folder.mkdir(parents=True, exist_ok=True)
    written: dict[str, int] = {}
    for name in names:
        (count,) = con.execute(f'SELECT count(*) FROM "{name}"').fetchone() or (0,)
        if name in existing:
            shutil.rmtree(folder / name)
        if not count:
            continue
        query = "SELECT * FROM runs"
        if name != "runs":  # the partition columns come from the event's run
            query = f'SELECT e.*, r.strategy, r.carriers FROM "{name}" e JOIN runs r USING (run_id)'

        target = str(folder / name).replace("'", "''")
        try:
            con.execute(
                f"COPY ({query}) TO '{target}' "
                f"(FORMAT parquet, PARTITION_BY ({', '.join(PARTITIONS)}))"
            )
        except duckdb.Error as err:
            raise DatabaseError(f"{folder / name}: {duckdb_message(err)}") from err
        written[name] = int(count)
    return written
