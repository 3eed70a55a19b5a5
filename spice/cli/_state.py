"""`spice state RUN.mcap --at T`: the whole system state at a time, by folding the log."""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from spice.cli._types import seconds
from spice.errors import UsageError
from spice.log import LogReader

__all__ = ["register"]


def register(commands: Any) -> None:
    """Add the `state` subcommand."""
    parser = commands.add_parser("state", help="the system state at a time of a run")
    parser.add_argument("log", help="an MCAP run log")
    parser.add_argument("--at", type=seconds, required=True, metavar="T", help="run time, seconds")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    from spice.runtime.state import state_at

    with LogReader(args.log) as log:
        span = log.time_range()
    end = 0.0 if span is None else span[1] / 1e9
    if not 0 <= args.at <= end:
        raise UsageError(f"--at {args.at}: expected a time between 0 and {end:.1f} s")
    at_ns = round(args.at * 1e9)
    # From the snapshot before T (taken on the first seek in this log), or folded from 0.
    state = state_at(Path(args.log), at_ns)
    if args.json:
        print(json.dumps(state, indent=2))
        return 0
    step = "" if state["stap_step"] is None else f" (STAP step {state['stap_step']})"
    real = " (as recorded)" if state.get("origin") == "real" else ""
    print(f"{state['run_id']} at {state['t_s']:.1f} s{step}{real}")
    for cid, c in state["carriers"].items():
        pose = c["pose"]
        where = (
            "off" if pose is None else f"({pose['x']:.2f}, {pose['y']:.2f}, {pose['theta']:+.2f})"
        )
        task = (
            "-"
            if c["task"] is None
            else f"task {c['task']['id']} {c['task']['variant']} done {c['task']['done']}"
        )
        plan = "" if c["plan"] is None else f", plan of {len(c['plan']['waypoints'])} cells"
        print(f"  {cid}  {c['state']:<18} {where:<22} {task}{plan}")
    for ws, s in state["workstations"].items():
        queue = ", ".join(q["carrier"] or "free" for q in s["queue"])
        print(f"  {ws:<16} {s['state']:<16} inside {s['carrier'] or '-':<10} queue [{queue}]")
    return 0
