"""`spice report SOURCE -o OUTDIR`: a campaign's statistics as report.json, .html and .pdf."""

from __future__ import annotations

import argparse
import math
from typing import Any

from spice.cli._types import seconds

__all__ = ["register"]


def register(commands: Any) -> None:
    """Add the `report` subcommand."""
    parser = commands.add_parser(
        "report",
        help="box plots, tests, effect sizes and error tables of a campaign: html, pdf, json",
        description="The report's chapter 5 for a runs database: per metric box plots, "
        "Shapiro-Wilk and Bartlett, t and Mann-Whitney tests pair by pair, ANOVA and "
        "Kruskal-Wallis across carrier counts, effect sizes, Holm-adjusted p-values, post-hoc "
        "tests and a finding; the errors by category; with --compare-with, where the campaign "
        "matches the reference's findings and where not. Writes OUTDIR/report.json, "
        "report.html and report.pdf.",
    )
    parser.add_argument(
        "source",
        metavar="SOURCE",
        help="a campaign folder (its runs.duckdb), a .duckdb file, or a folder of .mcap runs",
    )
    parser.add_argument("-o", "--output", required=True, metavar="OUTDIR", help="report folder")
    parser.add_argument(
        "--metric",
        action="append",
        default=[],
        metavar="NAME",
        help="one more numeric column of run_metrics to report (repeatable); the report's "
        "five are always in",
    )
    parser.add_argument(
        "--last",
        type=seconds,
        default=600.0,
        metavar="S",
        help="the metrics window: the last S seconds of each run (default 600, the report's "
        "10 minutes); 0 for the whole run",
    )
    parser.add_argument(
        "--compare-with",
        metavar="REFERENCE",
        help="set the campaign beside a reference's findings and error tables, with a verdict "
        "per finding: a shipped reference by name (paper: the lab report's chapter 5) or the "
        "path of a reference TOML",
    )
    parser.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    parser.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    from spice.errors import UsageError
    from spice.report.document import make_report

    last: float = args.last
    if not (last >= 0 and math.isfinite(last)):
        raise UsageError(f"--last {last:g}: expected seconds of 0 or more (0 for the whole run)")
    report, files = make_report(
        args.source,
        args.output,
        metrics=args.metric,
        last_s=last or None,
        progress=not args.no_progress,
        compare_with=args.compare_with,
    )
    tests = [r for m in report["metrics"] for r in (*m["pairs"], *m["omnibus"])]
    done = [r for r in tests if r["holm_p"] is not None]
    significant = sum(r["holm_p"] < report["alpha"] for r in done)
    print(
        f"{report['campaign']['runs']} runs, {len(report['metrics'])} metrics, "
        f"{len(done)} comparisons ({significant} significant after Holm, "
        f"{len(tests) - len(done)} not computable): {', '.join(str(f) for f in files)}"
    )
    replication = report.get("replication")
    if replication is not None:
        tally = replication["summary"]["all"]
        print(
            f"compared with {replication['reference']['name']}: {tally['matched']} of "
            f"{tally['findings']} findings matched, {tally['not_matched']} not matched, "
            f"{tally['not_comparable']} not comparable"
        )
    return 0
