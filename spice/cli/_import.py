"""`spice import BAG -o RUN.mcap`: a ROS 2 recording of the lab as a SPICE run log."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Any

from spice.cli._types import seconds
from spice.errors import UsageError

__all__ = ["register"]


def register(commands: Any) -> None:
    """Add the `import` subcommand."""
    parser = commands.add_parser(
        "import",
        help="import a ROS 2 bag (rosbag2: sqlite3 or MCAP) of a real run as a run log",
        description="Read a rosbag2 recording of the PolyBot lab and write a run log: state "
        "transitions, task milestones, poses from /tf and plans as SPICE events, every other "
        "message kept raw. Prints per topic how many messages were mapped, kept raw, "
        "unreadable, skipped (--last, --robots) and lost (a cut bag). The mapping is in the "
        "docstring of spice.ros2.importer.",
    )
    parser.add_argument("bag", help="a bag folder, or one .db3 or .mcap storage file")
    parser.add_argument("-o", "--out", required=True, metavar="RUN.mcap", help="the log to write")
    parser.add_argument(
        "--robots",
        metavar="ID,...",
        help="keep only these carriers (comma-separated; workstations are always kept)",
    )
    parser.add_argument(
        "--last",
        type=seconds,
        metavar="S",
        help="keep the last S seconds before the bag's end (the report analysed 600), with "
        "the state at the window's start; default: the whole bag",
    )
    parser.add_argument(
        "--strategy", metavar="S", help="the strategy the lab ran: stap, fpsp-sq or fpsp-dq"
    )
    parser.add_argument("--force", action="store_true", help="replace RUN.mcap if it exists")
    parser.add_argument(
        "--no-scene",
        dest="scene",
        action="store_false",
        help="leave out the viewer channels (/scene/...: floor, frames and scene for Foxglove)",
    )
    parser.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    parser.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    from spice.ros2.importer import import_bag  # rosbags only for this command

    out = Path(args.out)
    if out.exists() and not args.force:
        raise UsageError(f"{out}: file exists; choose another name, or replace it (--force)")
    robots = None if args.robots is None else [r for r in args.robots.split(",") if r.strip()]
    started = time.perf_counter()
    report = import_bag(
        args.bag,
        out,
        robots=robots,
        last_s=args.last,
        strategy=args.strategy,
        overwrite=args.force,
        progress=not args.no_progress,
        scene=args.scene,
    )
    for note in report.notes:
        print(f"spice: note: {note}", file=sys.stderr)
    if report.unknown_types:
        listed = ", ".join(f"{t} ({m})" for t, m in report.unknown_types.items())
        print(f"spice: note: types without a definition, kept raw: {listed}", file=sys.stderr)
    if report.unknown_states:
        names = ", ".join(sorted(report.unknown_states))
        print(
            f"spice: note: state names the stack does not have, kept as recorded: {names}",
            file=sys.stderr,
        )
    print("\n".join(report.lines()))
    window = report.window_s
    print(
        f"{out}: {report.events} events; carriers {', '.join(report.carriers) or 'none'}; "
        f"workstations {', '.join(report.workstations) or 'none'}; window {window[0]:.1f} to "
        f"{window[1]:.1f} s; {time.perf_counter() - started:.2f} s"
    )
    return 0
