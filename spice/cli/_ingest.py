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


def report_failures(report: IngestReport, done: str = "ingested") -> None:
    """One line on stderr per file that could not be read when others could; when none
    could, one error line naming them (`done`: what would have been done, for the message)."""
    if not report.ok:
        if not report.failed:
            raise UsageError(f"nothing was {done}: no .mcap files were given")
        shown = "; ".join(f"{path}: {why}" for path, why in report.failed[:3])
        more = len(report.failed) - 3
        rest = f"; and {more} more" if more > 0 else ""
        raise UsageError(f"nothing was {done}: {shown}{rest}")
    for path, why in report.failed:
        print(f"spice: skipped {path}: {why}", file=sys.stderr)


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
