"""`spice check RUN.mcap...`: the invariants every run must keep (`spice.checks`)."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

__all__ = ["register"]


def register(commands: Any) -> None:
    """Add the `check` subcommand."""
    parser = commands.add_parser(
        "check",
        help="check runs against the invariants (tasks, queue points, motion, plans)",
        description="Tasks conserved, a queue point held by one carrier at most, no carrier "
        "faster than a PolyBot, stepped plans conflict-free; exit 1 if any run breaks one.",
    )
    parser.add_argument("logs", nargs="+", help="run logs, or folders of them")
    parser.add_argument("--limit", type=int, default=10, help="violations shown per run")
    parser.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    from spice.checks import check_log

    logs: list[Path] = []
    for name in args.logs:
        path = Path(name)
        logs += sorted(path.rglob("*.mcap")) if path.is_dir() else [path]
    broken = 0
    for log in logs:
        found = check_log(log)
        if not found:
            print(f"{log}: ok")
            continue
        broken += 1
        print(f"{log}: {len(found)} violation(s)")
        for violation in found[: args.limit]:
            print(f"  {violation}")
        if len(found) > args.limit:
            print(f"  ... and {len(found) - args.limit} more")
    if len(logs) > 1:
        print(f"{len(logs) - broken} of {len(logs)} runs keep every invariant")
    return 1 if broken else 0
