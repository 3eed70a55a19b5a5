"""`spice plot RUN.mcap -o run.png`: the floor with the carriers' traces, or one instant."""

from __future__ import annotations

import argparse
import time
from pathlib import Path
from typing import Any

from spice.cli._types import seconds
from spice.errors import UsageError

__all__ = ["register"]


def register(commands: Any) -> None:
    """Add the `plot` subcommand."""
    parser = commands.add_parser(
        "plot",
        help="draw the floor with the carriers' traces, or their poses and plans at one time",
        description="Draw a run on its floor map: workstations, queue points and the start "
        "pose, with each carrier's trace and the contacts; with --at, each carrier's pose, "
        "state and the rest of its plan at that time, and the workstation states.",
    )
    parser.add_argument("log", help="an MCAP run log")
    parser.add_argument(
        "-o", "--output", required=True, metavar="FILE", help="the figure: .png, .svg or .pdf"
    )
    parser.add_argument("--at", type=seconds, metavar="T", help="draw the floor at T seconds")
    parser.add_argument(
        "--from",
        dest="from_s",
        type=seconds,
        metavar="S",
        help="traces from S seconds (default: the start)",
    )
    parser.add_argument(
        "--until",
        dest="until_s",
        type=seconds,
        metavar="S",
        help="traces up to S seconds (default: the end)",
    )
    parser.add_argument(
        "--scenario",
        metavar="NAME_OR_PATH",
        help="the scenario, if the log's RunStarted does not name a loadable one",
    )
    parser.add_argument("--dpi", type=float, default=120.0, help="resolution (default 120)")
    parser.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    # Imported here: matplotlib takes a third of a second to import, which the
    # other subcommands should not pay.
    from spice.report import FIGSIZE, plot_format, plot_run, save_plot

    out = Path(args.output)
    fmt = plot_format(out)  # a bad extension fails before the log is read
    if not 10 <= args.dpi <= 1200:
        raise UsageError(f"--dpi {args.dpi:g}: expected 10 to 1200 dots per inch.")
    started = time.perf_counter()
    fig = plot_run(
        args.log, at_s=args.at, from_s=args.from_s, until_s=args.until_s, scenario=args.scenario
    )
    save_plot(fig, out, args.dpi)
    if fmt == "png":
        size = " x ".join(f"{round(side * args.dpi)}" for side in FIGSIZE) + " px"
    else:
        size = " x ".join(f"{side:g}" for side in FIGSIZE) + " in"
    print(f"wrote {out} ({size}) in {time.perf_counter() - started:.2f} s")
    return 0
