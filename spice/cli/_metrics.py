"""`spice metrics RUN.mcap`: the report's metrics (section 5.2.1) of one run log."""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

from spice.analysis import Metrics, metrics_of_reader
from spice.cli._types import seconds
from spice.errors import UsageError
from spice.log import LogReader

__all__ = ["register"]

_ROWS = (
    ("tasks completed", "tasks_completed", "{}"),
    ("mean task time", "mean_task_time_s", "{:.3f} s"),
    ("mean cycle time", "mean_cycle_time_s", "{:.3f} s"),
    ("mean occupancy", "mean_occupancy_pct", "{:.2f} %"),
    ("mean enqueued time", "mean_enqueued_time_s", "{:.3f} s"),
    ("contacts", "contacts", "{}"),
    # Only the carriers' ERROR state: the report's error categories (deadlocks, collisions,
    # rescues) are counted below it, apart.
    ("ERROR states", "errors", "{}"),
    ("tasks aborted", "tasks_aborted", "{}"),
)


def register(commands: Any) -> None:
    """Add the `metrics` subcommand."""
    parser = commands.add_parser(
        "metrics",
        help="tasks, task/cycle/enqueued times, occupancy, contacts, errors of a run",
        description="The metrics of report section 5.2.1 over the last S seconds of a run; "
        "the definitions are in the docstring of spice.analysis.metrics.",
    )
    parser.add_argument("log", help="an MCAP run log")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument(
        "--last",
        type=seconds,
        default=600.0,
        metavar="S",
        help="the window: the last S seconds of the run (default 600, the report's "
        "10 minutes); 0 for the whole run",
    )
    parser.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    last: float = args.last
    if not last >= 0:  # also refuses NaN
        raise UsageError(f"--last {last:g}: expected seconds of 0 or more (0 for the whole run)")
    with LogReader(args.log) as log:
        metrics = metrics_of_reader(log, last or None)
        report = log.report
        taxonomy = _taxonomy(log, metrics)
    if args.json:
        out = metrics.to_json()
        if taxonomy is not None:
            out["errors_by_category"] = taxonomy
        print(json.dumps(out, indent=2))
    else:
        _print_table(metrics)
        if taxonomy is not None:
            width = max(len(c) for c in taxonomy)
            print("errors by category (report 5.2.2; apart from the ERROR states above)")
            for category, count in taxonomy.items():
                print(f"  {category:<{width}}  {count}")
    if not report.clean:
        print(
            f"spice: {args.log}: the file was not closed cleanly: "
            f"{report.end_reason or 'it has no summary'}; the metrics are over its readable part, "
            f"up to {metrics.window_s[1]:.3f} s",
            file=sys.stderr,
        )
    if report.unreadable:
        skipped = ", ".join(f"{n} on {topic}" for topic, n in sorted(report.unreadable.items()))
        print(
            f"spice: {args.log}: skipped messages that did not decode: {skipped}", file=sys.stderr
        )
    return 0


def _print_table(metrics: Metrics) -> None:
    values = metrics.to_json()
    names = [name for name, _, _ in _ROWS] + [f"  {ws}" for ws in metrics.per_workstation]
    width = max(len(name) for name in [*names, "window"])
    start, end = metrics.window_s
    print(f"{'window':<{width}}  {start:.3f} s to {end:.3f} s ({end - start:.3f} s)")
    for name, key, fmt in _ROWS:
        value = values[key]
        print(f"{name:<{width}}  {'none' if value is None else fmt.format(value)}")
    if metrics.per_workstation:
        print("occupancy per workstation")
        for ws, pct in metrics.per_workstation.items():
            print(f"{'  ' + ws:<{width}}  {pct:.2f} %")


def _taxonomy(log: LogReader, metrics: Metrics) -> dict[str, int] | None:
    """The error categories of report 5.2.2 in the metrics window; None without a scenario."""
    from spice.analysis.taxonomy import NoFloor, errors_of

    start, end = (round(t * 1e9) for t in metrics.window_s)
    try:
        return errors_of(log, (start, end))
    except NoFloor:
        return None  # e.g. a log without a scenario: no simulated gantries to judge by
