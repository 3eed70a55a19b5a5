"""`spice render RUN.mcap -o run.gif|run.mp4`: an animation of the run on its floor."""

from __future__ import annotations

import argparse
from typing import Any

from spice.cli._types import seconds

__all__ = ["register"]


def register(commands: Any) -> None:
    """Add the `render` subcommand."""
    parser = commands.add_parser(
        "render",
        help="animate a run on its floor as a GIF or an MP4",
        description="Animate a run on its floor map: each carrier's pose, heading, state "
        "(its colour), number, trail and the rest of its plan, the queue points and the "
        "workstation states, one frame per 1/fps of video time, where video time is run "
        "time divided by --speed.",
    )
    parser.add_argument("log", help="an MCAP run log")
    parser.add_argument(
        "-o", "--output", required=True, metavar="FILE", help="the video: .gif or .mp4 (H.264)"
    )
    parser.add_argument(
        "--from", dest="from_s", type=seconds, metavar="S", help="from S seconds (default 0)"
    )
    parser.add_argument(
        "--to", dest="to_s", type=seconds, metavar="S", help="to S seconds (default: the end)"
    )
    parser.add_argument(
        "--speed",
        type=float,
        default=1.0,
        metavar="X",
        help="run seconds per video second (default 1: real time)",
    )
    parser.add_argument(
        "--fps",
        type=int,
        default=10,
        metavar="N",
        help="frames per second of video (default 10; at most 50 for .gif, 60 for .mp4)",
    )
    parser.add_argument(
        "--dpi",
        type=float,
        default=100.0,
        metavar="D",
        help="resolution: 8 x 5 inches at D dots per inch (default 100)",
    )
    parser.add_argument(
        "--scenario",
        metavar="NAME_OR_PATH",
        help="the scenario, if the log's RunStarted does not name a loadable one",
    )
    parser.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    parser.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    # Imported here: matplotlib and PyAV take a while to import, which the other
    # subcommands should not pay.
    from spice.report.render import render_run

    done = render_run(
        args.log,
        args.output,
        from_s=args.from_s,
        to_s=args.to_s,
        speed=args.speed,
        fps=args.fps,
        dpi=args.dpi,
        scenario=args.scenario,
        show_progress=not args.no_progress,
    )
    rate = done.frames / done.wall_s if done.wall_s > 0 else float("inf")
    print(
        f"wrote {done.path}: {done.frames} frames at {done.fps} fps, {done.video_s:.1f} s of "
        f"video (run time {done.from_s:.1f} to {done.to_s:.1f} s at {done.speed:g}x), "
        f"{done.width} x {done.height} px, {_size(done.bytes)}, in {done.wall_s:.1f} s "
        f"({rate:.1f} frames/s)"
    )
    return 0


def _size(count: int) -> str:
    if count < 1 << 20:
        return f"{count / 1024:.1f} KiB"
    return f"{count / (1 << 20):.2f} MiB"
