"""`spice view RUN.mcap`: serve a recorded run to Foxglove, with play, pause, speed and seek."""

from __future__ import annotations

import argparse
import math
import sys
from typing import TYPE_CHECKING, Any

from spice.cli._types import LOOPBACK, port
from spice.errors import UsageError

if TYPE_CHECKING:
    from spice.floor import OccupancyMap
    from spice.live import LiveServer
    from spice.log import LogReader
    from spice.scenario import Scenario

__all__ = ["register"]


def register(commands: Any) -> None:
    """Add the `view` subcommand."""
    parser = commands.add_parser(
        "view",
        help="serve a recorded run over the Foxglove WebSocket protocol, with playback controls",
        description="Serve a recorded run over the Foxglove WebSocket protocol (Foxglove: Open "
        "connection, Foxglove WebSocket, ws://HOST:PORT): its scene and its events, paced to "
        "the wall clock, with Foxglove's play, pause, speed and seek. A log without viewer "
        "channels has its scene drawn from its events. Ctrl-C stops it.",
    )
    parser.add_argument("log", help="an MCAP run log")
    parser.add_argument(
        "--host", default=LOOPBACK, help=f"the address to serve on (default {LOOPBACK}: "
        "this machine only; 0.0.0.0 serves every network the machine is on)",
    )  # fmt: skip
    parser.add_argument(
        "--port", type=port, default=8765, help="the TCP port (default 8765; 0: any free one)"
    )
    parser.add_argument(
        "--speed", type=float, default=1.0, help="times real time to start at (default 1)"
    )
    parser.add_argument("--loop", action="store_true", help="start again at the end")
    parser.add_argument(
        "--scenario",
        metavar="NAME_OR_PATH",
        help="the scenario, for a log without viewer channels whose RunStarted names none",
    )
    parser.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    from spice.live import MAX_SPEED, MIN_SPEED, load_recording, serve_log

    if not (math.isfinite(args.speed) and MIN_SPEED <= args.speed <= MAX_SPEED):
        raise UsageError(
            f"view: --speed {args.speed:g} is not a speed from {MIN_SPEED:g} to {MAX_SPEED:g}"
        )
    recording = load_recording(args.log, lambda log: _scene_of(log, args.scenario))

    def ready(server: LiveServer) -> None:
        span = (recording.end_ns - recording.start_ns) / 1e9
        print(f"serving {args.log} ({span:.1f} s, {len(recording.times)} messages) at "
              f"{server.url} (Foxglove: Open connection, Foxglove WebSocket)")  # fmt: skip
        app = server.app_url()
        if app is not None:
            print(f"  or open {app}")
        sys.stdout.flush()

    try:
        serve_log(recording, args.host, args.port, speed=args.speed, loop=args.loop, ready=ready)
    except KeyboardInterrupt:
        print("stopped", file=sys.stderr)
    return 0


def _scene_of(log: LogReader, given: str | None) -> tuple[Scenario | None, OccupancyMap | None]:
    from spice.floor import load_map
    from spice.report import read_header, resolve_scenario

    scenario = resolve_scenario(log, read_header(log), given)
    return scenario, load_map(scenario.floor)
