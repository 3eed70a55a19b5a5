"""`spice sql runs.duckdb "SELECT ..."`: one query on a runs database, read-only by default."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from spice.cli._types import seconds
from spice.errors import SpiceError, UsageError

__all__ = ["register"]


def register(commands: Any) -> None:
    """Add the `sql` subcommand."""
    parser = commands.add_parser(
        "sql",
        help="query a runs database made by `spice ingest`",
        description="Run one SQL query (DuckDB dialect) on a runs database and print an "
        "aligned table, or write CSV, JSON or Parquet. The database is opened read-only, "
        "without access to files, network or extensions and with its settings locked; "
        "--allow-write lifts only the read-only part. docs/sql.md has examples.",
    )
    parser.add_argument("db", help="a database made by spice ingest")
    parser.add_argument("query", help='the SQL, e.g. "SELECT * FROM run_metrics"')
    parser.add_argument(
        "--format", choices=("table", "csv", "json", "parquet"), default="table", dest="fmt"
    )
    parser.add_argument("-o", "--output", metavar="FILE", help="write the result to FILE")
    parser.add_argument(
        "--allow-write", action="store_true", help="open the database read-write (CREATE, INSERT)"
    )
    parser.add_argument(
        "--timeout",
        type=seconds,
        default=60.0,
        metavar="S",
        help="stop the query after S seconds (default 60)",
    )
    parser.add_argument(
        "--memory-limit", default="2GB", metavar="SIZE", help="DuckDB's memory limit (default 2GB)"
    )
    parser.add_argument(
        "--max-rows",
        type=int,
        default=1000,
        metavar="N",
        help="rows the table shows (default 1000; 0: all); files get every row",
    )
    parser.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    from spice.analysis.database import connect_for_queries
    from spice.analysis.query import fetch_all, fetch_rows, run_query
    from spice.analysis.results import to_text, write_parquet

    if not args.timeout > 0:
        raise UsageError(f"--timeout {args.timeout:g}: expected seconds above 0")
    if args.max_rows < 0:
        raise UsageError(f"--max-rows {args.max_rows}: expected 0 (all rows) or more")
    if args.fmt == "parquet" and args.output is None:
        raise UsageError("--format parquet needs -o FILE: Parquet is not for a terminal")
    out = None if args.output is None else Path(args.output)
    con = connect_for_queries(args.db, allow_write=args.allow_write, memory_limit=args.memory_limit)
    try:
        if args.fmt == "parquet":
            assert out is not None

            def frame(cursor: Any) -> Any:
                if cursor.description is None:
                    raise UsageError("the statement returns no result to write")
                return cursor.df(), [str(d[1]) for d in cursor.description]

            df, types = run_query(con, args.query, frame, timeout_s=args.timeout)
            _write(out, lambda: write_parquet(df, types, out))
            print(f"wrote {len(df)} rows to {out}")
            return 0
        shown = args.max_rows or None
        fetch = fetch_all if out is not None or args.fmt != "table" else fetch_rows(shown)
        result = run_query(con, args.query, fetch, timeout_s=args.timeout)
    finally:
        con.close()
    text = to_text(result, args.fmt)
    if out is None:
        sys.stdout.write(text)
        if result.more:
            print(
                f"spice: showing the first {args.max_rows} rows; --max-rows 0 shows all, "
                "--format csv -o FILE writes all",
                file=sys.stderr,
            )
    else:
        _write(out, lambda: out.write_text(text, encoding="utf-8"))
        print(f"wrote {len(result.rows)} rows to {out}")
    return 0


def _write(out: Path, write: Any) -> None:
    try:
        write()
    except OSError as err:
        raise SpiceError(f"{out}: cannot write: {err.strerror}") from err
