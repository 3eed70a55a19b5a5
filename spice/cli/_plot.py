"""`spice plot RUN.mcap -o run.png`: the floor with the carriers' traces, or one instant;
with `--heat`, a congestion heat map of a run or of a runs database."""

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
        "state and the rest of its plan at that time, and the workstation states. With "
        "--heat, each 0.25 m floor cell coloured by the time carriers spent there, the "
        "time they stood there waiting (stopped with a task, not being processed) or the "
        "contacts there; of a log, or of a .duckdb database one panel per strategy and "
        "carrier count (means per run).",
    )
    parser.add_argument("log", help="an MCAP run log (with --heat also a .duckdb database)")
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
    heat = parser.add_argument_group("heat maps")
    heat.add_argument(
        "--heat",
        metavar="QUANTITY",
        help="a congestion heat map: occupied, waiting or contacts (views/heat.sql)",
    )
    heat.add_argument(
        "--last",
        type=seconds,
        default=600.0,
        metavar="S",
        help="the heat map's window: the last S seconds of each run (default 600, as "
        "`spice metrics`; 0 for whole runs)",
    )
    heat.add_argument("--strategy", help="of a database, only this strategy's panels")
    heat.add_argument("--carriers", type=int, metavar="N", help="of a database, only N carriers")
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
    if args.heat is not None:
        fig = _heat(args)
    else:
        _no_heat_options(args)
        fig = plot_run(
            args.log, at_s=args.at, from_s=args.from_s, until_s=args.until_s, scenario=args.scenario
        )
    save_plot(fig, out, args.dpi)
    inches = tuple(fig.get_size_inches()) if args.heat is not None else FIGSIZE
    if fmt == "png":
        # as Agg sizes its canvas: truncated
        size = " x ".join(f"{int(side * args.dpi)}" for side in inches) + " px"
    else:
        size = " x ".join(f"{side:g}" for side in inches) + " in"
    print(f"wrote {out} ({size}) in {time.perf_counter() - started:.2f} s")
    return 0


def _heat(args: argparse.Namespace) -> Any:
    from spice.report.heatplot import plot_heat_source

    for flag, value in (("--at", args.at), ("--from", args.from_s), ("--until", args.until_s)):
        if value is not None:
            raise UsageError(f"{flag}: a heat map's window is --last S; leave out {flag}.")
    last: float = args.last
    if not last >= 0:  # also refuses NaN
        raise UsageError(f"--last {last:g}: expected seconds of 0 or more (0 for whole runs)")
    return plot_heat_source(
        args.log,
        args.heat,
        last_s=last or None,
        strategy=args.strategy,
        carriers=args.carriers,
        scenario=args.scenario,
    )


def _no_heat_options(args: argparse.Namespace) -> None:
    """Refuse the heat map's options (and a database) without --heat."""
    from spice.report.heatplot import is_database

    if is_database(args.log):
        raise UsageError(f"{args.log}: a database has no traces; plot it with --heat QUANTITY.")
    for flag, value in (("--strategy", args.strategy), ("--carriers", args.carriers)):
        if value is not None:
            raise UsageError(f"{flag} picks panels of a heat map; add --heat QUANTITY.")
