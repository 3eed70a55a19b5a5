"""`spice campaign FILE -o DIR`: run a campaign's factorial design and ingest its logs."""

from __future__ import annotations

import argparse
import sys
from typing import Any

from spice.cli._types import seconds

__all__ = ["register"]


def register(commands: Any) -> None:
    """Add the `campaign` subcommand."""
    parser = commands.add_parser(
        "campaign",
        help="run a campaign file's runs in parallel and ingest them into DuckDB",
        description="Expand a campaign TOML (factors x levels x repetitions) into runs, "
        "simulate those not yet in DIR on all cores, and ingest every log into "
        "DIR/runs.duckdb. Rerunning continues where a killed campaign stopped. "
        "--executor dask --scheduler ADDRESS runs them on a dask cluster instead.",
    )
    parser.add_argument(
        "file",
        metavar="FILE",
        help="the campaign TOML (pipelines/paper.toml), or a shipped one by name: paper, demo",
    )
    parser.add_argument("--reps", type=int, metavar="N", help="repetitions instead of the file's")
    parser.add_argument(
        "--duration", type=seconds, metavar="S", help="seconds per run instead of the file's"
    )
    parser.add_argument("--jobs", type=int, metavar="J", help="processes (default: all cores)")
    parser.add_argument(
        "--executor",
        choices=("local", "dask"),
        default="local",
        help="local processes (default) or an existing dask.distributed cluster",
    )
    parser.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="the dask scheduler (tcp://host:8786); DIR must be a folder the workers share",
    )
    parser.add_argument("-o", "--output", required=True, metavar="DIR", help="the logs' folder")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    parser.add_argument(
        "--no-scene",
        dest="scene",
        action="store_false",
        help="the logs without their viewer channels (/scene/...: for Foxglove)",
    )
    parser.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    from spice.campaign import load_plan, run_campaign
    from spice.cli._ingest import report_failures

    plan = load_plan(args.file, repetitions=args.reps, duration_s=args.duration)
    result = run_campaign(
        plan,
        args.output,
        jobs=args.jobs,
        progress=not args.no_progress,
        executor=args.executor,
        scheduler=args.scheduler,
        scene=args.scene,
    )
    assert result.ingest is not None
    report_failures(result.ingest)
    removed = (
        f" ({len(result.removed)} unfinished temporary logs removed)" if result.removed else ""
    )
    print(
        f"{plan.campaign.name}: {len(plan.runs)} runs, {len(result.ran)} simulated, "
        f"{len(result.skipped)} already done{removed}, in {result.wall_s:.1f} s; "
        f"{result.db}: {len(result.ingest.added)} added, {len(result.ingest.replaced)} "
        f"replaced, {result.ingest.unchanged} unchanged"
    )
    for file_name, broken in sorted(result.broken.items()):
        print(f"spice: {file_name} breaks {len(broken)} invariant(s): {broken[0]}", file=sys.stderr)
    if result.broken:
        print(
            f"spice: {len(result.broken)} run(s) break the invariants of spice.checks; "
            "their logs are kept (spice check LOG shows every violation)",
            file=sys.stderr,
        )
        return 1
    return 0
