"""`spice export RUNS... --parquet DIR` or `spice export RUN.mcap --rosbag2 DIR`.

Parquet: the tables of `spice ingest`, hive-partitioned by strategy and
carriers. rosbag2: one run as a ROS 2 bag (MCAP storage, CDR) with the topics
the PolyBot stack published, for `ros2 bag play`, RViz or `spice import`.
"""

from __future__ import annotations

import argparse
from typing import Any

from spice.errors import UsageError

__all__ = ["register"]


def register(commands: Any) -> None:
    """Add the `export` subcommand."""
    parser = commands.add_parser(
        "export",
        help="write run logs as Parquet tables, or one run as a ROS 2 bag",
        description="--parquet DIR: the tables of `spice ingest` (runs and one per event type) "
        "as Parquet under DIR/<table>/strategy=<s>/carriers=<n>/, for DuckDB, Spark or any "
        "engine that reads hive-partitioned Parquet. --rosbag2 DIR: one run as a rosbag2 "
        "folder (MCAP storage, CDR, message definitions embedded) with /tf, /tf_static, /map, "
        "/planned_paths, a nav_msgs/Path per carrier on /<carrier>/plan, /task_data and each "
        "agent's robot_state_transition_event, as the "
        "PolyBot stack published them; `ros2 bag play DIR` feeds it to RViz or a ROS 2 stack.",
    )
    parser.add_argument("runs", nargs="+", metavar="RUNS", help="MCAP files or folders of them")
    target = parser.add_mutually_exclusive_group(required=True)
    target.add_argument("--parquet", metavar="DIR", help="write Parquet tables to this folder")
    target.add_argument("--rosbag2", metavar="DIR", help="write one run as a ROS 2 bag folder")
    parser.add_argument(
        "--force", action="store_true", help="replace tables already in DIR, or the bag DIR"
    )
    parser.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    parser.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    if args.rosbag2 is not None:
        return _rosbag2(args)
    from spice.analysis.export import export_parquet
    from spice.cli._ingest import report_failures

    report = export_parquet(
        args.runs, args.parquet, overwrite=args.force, progress=not args.no_progress
    )
    report_failures(report.ingest, "exported")
    rows = sum(report.tables.values())
    print(
        f"wrote {len(report.tables)} tables ({rows} rows) of {report.ingest.ok} runs "
        f"to {args.parquet}, partitioned by strategy and carriers"
    )
    return 0


def _rosbag2(args: argparse.Namespace) -> int:
    import sys

    from spice.ros2.export import export_rosbag2

    if len(args.runs) != 1:
        raise UsageError(
            f"--rosbag2 writes one run as one bag; got {len(args.runs)} logs "
            f"({', '.join(args.runs)}): export them one at a time"
        )
    report = export_rosbag2(
        args.runs[0], args.rosbag2, overwrite=args.force, progress=not args.no_progress
    )
    print(f"wrote {report.messages} messages on {len(report.topics)} topics to {args.rosbag2}")
    for topic, count in report.topics.items():
        print(f"  {topic:<48} {count}")
    if report.scenario is None:
        print(
            f"spice: {args.runs[0]}: names no scenario this installation has; "
            "the bag has no /map and no workstation frames on /tf_static",
            file=sys.stderr,
        )
    if report.not_exported:
        skipped = ", ".join(f"{n} {kind}" for kind, n in report.not_exported.items())
        print(f"not in the ROS 2 recordings, left out: {skipped}")
    if report.lost_fields:
        lost = ", ".join(f"{name} of {n}" for name, n in report.lost_fields.items())
        print(f"fields the messages have no place for: {lost}")
    if report.wrapped_task_ids:
        print(f"task ids above 255 sent modulo 256 (TaskData.task_id is uint8): "
              f"{report.wrapped_task_ids} tasks")  # fmt: skip
    if not report.clean:
        print(
            f"spice: {args.runs[0]}: the file was not closed cleanly "
            f"({report.end_reason or 'no summary'}); exported its readable part",
            file=sys.stderr,
        )
    return 0
