"""`spice export RUNS... --parquet DIR`: run logs as Parquet, partitioned by strategy, carriers."""

from __future__ import annotations

import argparse
from typing import Any

__all__ = ["register"]


def register(commands: Any) -> None:
    """Add the `export` subcommand."""
    parser = commands.add_parser(
        "export",
        help="write run logs as Parquet tables, hive-partitioned by strategy and carriers",
        description="Write the tables of `spice ingest` (runs and one per event type) as "
        "Parquet under DIR/<table>/strategy=<s>/carriers=<n>/, for DuckDB, Spark or any "
        "engine that reads hive-partitioned Parquet.",
    )
    parser.add_argument("runs", nargs="+", metavar="RUNS", help="MCAP files or folders of them")
    parser.add_argument("--parquet", required=True, metavar="DIR", help="the folder to write")
    parser.add_argument("--force", action="store_true", help="replace tables already in DIR")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    parser.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    from spice.analysis.export import export_parquet
    from spice.cli._ingest import report_failures

    report = export_parquet(
        args.runs, args.parquet, overwrite=args.force, progress=not args.no_progress
    )
    report_failures(report.ingest)
    rows = sum(report.tables.values())
    print(
        f"wrote {len(report.tables)} tables ({rows} rows) of {report.ingest.ok} runs "
        f"to {args.parquet}, partitioned by strategy and carriers"
    )
    return 0
