"""`spice ingest RUNS... --db runs.duckdb`: run logs into a DuckDB database for SQL."""

from __future__ import annotations

import argparse
import sys
import time
from typing import TYPE_CHECKING, Any

from spice.errors import UsageError

if TYPE_CHECKING:
    from spice.analysis.ingest import IngestReport

__all__ = ["register", "report_failures"]


def register(commands: Any) -> None:
    """Add the `ingest` subcommand."""
    parser = commands.add_parser(
        "ingest",
        help="load run logs into a DuckDB database (tables per event type, views)",
        description="Load MCAP run logs into a DuckDB database: a runs table, one table per "
        "event type and the views of spice/analysis/views. A file already ingested with the "
        "same SHA-256 is skipped; a changed file replaces its run's rows. docs/sql.md "
        "has example queries.",
    )
    parser.add_argument("runs", nargs="+", metavar="RUNS", help="MCAP files or folders of them")
    parser.add_argument("--db", required=True, metavar="FILE", help="the database (made if new)")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    parser.set_defaults(func=_run)


def report_failures(report: IngestReport) -> None:
    """One line on stderr per file that could not be read, and an error if none could."""
    for path, why in report.failed:
        print(f"spice: skipped {path}: {why}", file=sys.stderr)
    if not report.ok:
        if report.failed:
            raise UsageError(
                f"nothing was ingested: none of the {len(report.failed)} files or folders "
                "given could be read"
            )
        raise UsageError("nothing was ingested: no .mcap files were given")


def _run(args: argparse.Namespace) -> int:
    from spice.analysis.ingest import ingest_runs  # duckdb and pandas only for this command

    started = time.perf_counter()
    report = ingest_runs(args.runs, args.db, progress=not args.no_progress)
    report_failures(report)
    print(
        f"{args.db}: {len(report.added)} runs added, {len(report.replaced)} replaced, "
        f"{report.unchanged} unchanged, {len(report.failed)} failed; "
        f"{report.events} events in {time.perf_counter() - started:.2f} s"
    )
    return 0
