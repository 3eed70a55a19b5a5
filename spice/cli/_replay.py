"""`spice replay RUN.mcap`: re-derive every decision of a run from its inputs and check it."""

from __future__ import annotations

import argparse
import os
import sys
import time
from typing import Any

# The command line is built before any command runs: only light modules at the top.
from spice.errors import SpiceError
from spice.kernel.choices import SCOPES

__all__ = ["register"]


def register(commands: Any) -> None:
    """Add the `replay` subcommand."""
    parser = commands.add_parser("replay", help="check a run's decisions by replaying its inputs")
    parser.add_argument("log", help="an MCAP run log")
    parser.add_argument(
        "--scope",
        choices=SCOPES,
        default="all",
        help="all: re-derive every event, the simulator's too (default); control: take the "
        "simulator's poses and contacts as recorded, as a real robot's, and check every "
        "decision of the control system against them (several times faster)",
    )
    parser.add_argument(
        "-j",
        "--jobs",
        type=int,
        default=0,
        metavar="N",
        help="with --scope control: check the run in N time segments at once, one per core, "
        "each later one starting from the fold of the log before it (default: the cores this "
        "process may use; 1: one sequence); a log of less than 16 MiB of data is checked in "
        "one sequence, where segments cost more than they save",
    )
    parser.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    from spice.runtime.replay import Divergence, replay
    from spice.runtime.segments import ByChunks

    if args.jobs < 0:
        raise SpiceError(f"--jobs {args.jobs}: expected a number of cores, 1 or more (0: all)")
    jobs = args.jobs or _cores()
    started = time.perf_counter()
    try:
        result = replay(args.log, args.scope, segmenter=ByChunks(jobs) if jobs > 1 else None)
    except Divergence as err:
        print(f"spice: {args.log}: diverges at {err}", file=sys.stderr)
        return 1
    wall = time.perf_counter() - started
    what = "" if result.scope == "all" else ", the simulator's taken as recorded"
    if result.live:
        what = ", from the robots' poses as recorded (a live run)"
    if result.segments > 1:
        what += f"; {result.segments} segments at once"
    print(
        f"{args.log}: {result.events} events checked ({result.decisions} decisions{what}) "
        f"in {wall:.2f} s"
    )
    print(f"decision digest {result.digest}")
    if not result.complete:
        print(
            f"note: the log ends before the run did ({result.end_reason or 'no RunEnded'}); "
            "checked up to its end"
        )
    return 0


def _cores() -> int:
    """The cores this process may run on."""
    if hasattr(os, "sched_getaffinity"):
        return len(os.sched_getaffinity(0))
    return os.cpu_count() or 1
