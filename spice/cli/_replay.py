"""`spice replay RUN.mcap`: re-derive every decision of a run from its inputs and check it."""

from __future__ import annotations

import argparse
import sys
import time
from typing import Any

# The command line is built before any command runs: only light modules at the top.
from spice.runtime.choices import SCOPES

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
    parser.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    from spice.runtime.replay import Divergence, load_recording, replay

    started = time.perf_counter()
    recording = load_recording(args.log)
    try:
        result = replay(recording, args.scope)
    except Divergence as err:
        print(f"spice: {args.log}: diverges at {err}", file=sys.stderr)
        return 1
    wall = time.perf_counter() - started
    what = "" if result.scope == "all" else ", the simulator's taken as recorded"
    print(
        f"{args.log}: {result.events} events checked ({result.decisions} decisions{what}) "
        f"in {wall:.2f} s"
    )
    print(f"decision digest {result.digest}")
    if not result.complete:
        print(
            f"note: the log ends before the run did ({recording.end_reason}); checked up to its end"
        )
    return 0
