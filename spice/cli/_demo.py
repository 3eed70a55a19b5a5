"""`spice demo`: the main job on the built-in lab scenario."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from spice.sample import write_sample

__all__ = ["register"]


def register(commands: Any) -> None:
    """Add the `demo` subcommand."""
    parser = commands.add_parser(
        "demo", help="write a sample log of the lab floor (until the simulator lands)"
    )
    parser.add_argument("-o", "--output", default="runs/demo.mcap", help="the log to write")
    parser.add_argument("--carriers", type=int, default=5)
    parser.add_argument("--duration", type=float, default=120.0, metavar="S")
    parser.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    out = Path(args.output)
    out.parent.mkdir(parents=True, exist_ok=True)
    count = write_sample(out, carriers=args.carriers, duration_s=args.duration)
    print(f"wrote {count} events to {out}")
    return 0
