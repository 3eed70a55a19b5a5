"""`spice replan RUN.mcap --allocator A [--from T] -o OUT.mcap`: a counterfactual run."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from spice.cli._types import seconds
from spice.errors import UsageError

__all__ = ["register"]


def register(commands: Any) -> None:
    """Add the `replan` subcommand."""
    parser = commands.add_parser(
        "replan", help="re-run a recorded run's inputs with a strategy swapped"
    )
    parser.add_argument("log", help="an MCAP run log, simulated or imported (spice import)")
    parser.add_argument(
        "--strategy", help="the traffic strategy to use instead (required for an imported run)"
    )
    parser.add_argument("--queues", help="the queue strategy to use instead")
    parser.add_argument("--allocator", help="the workstation allocator to use instead")
    parser.add_argument("--priority", help="FPSP's priority scheme to use instead")
    parser.add_argument(
        "--from",
        dest="from_s",
        type=seconds,
        metavar="T",
        help="fork at run time T (seconds): keep the history before it",
    )
    parser.add_argument("-o", "--output", required=True, help="the new log")
    parser.add_argument("--force", action="store_true", help="replace the new log if it exists")
    parser.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    from spice.runtime.replan import replan_log

    names = ("strategy", "queues", "allocator", "priority")
    swap = {k: v for k in names if (v := getattr(args, k))}
    if Path(args.output).resolve() == Path(args.log).resolve():
        raise UsageError(f"-o {args.output}: the new log must not replace the run it re-plans")
    # A simulated run or an imported recording (`spice.runtime.replan_real`).
    result = replan_log(args.log, args.output, swap=swap, from_s=args.from_s, overwrite=args.force)
    print(
        f"wrote {result.events} events to {args.output}: {result.end_ns / 1e9:.1f} s of run "
        f"time in {result.wall_s:.2f} s"
    )
    return 0
