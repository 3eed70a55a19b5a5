"""`spice run`: simulate a scenario and record the run to one MCAP log (`--live`: and serve
it to Foxglove while it happens)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

from spice.cli._robots import add_robot_options, domain_of, names_of, robot_map
from spice.cli._types import address, seconds
from spice.errors import UsageError

if TYPE_CHECKING:
    from spice.live import LiveServer
from spice.kernel.choices import ALLOCATORS, QUEUES
from spice.kernel.strategies import strategy_names

__all__ = ["register"]

#: When a live run says which robots it has not heard from.
_WAIT_NS = 5_000_000_000
#: A live run's control period: poses come at 10 Hz per robot, each at its own phase, and
#: one waits at most a period to be acted on.
_ROBOT_PERIOD_MS = 20


def register(commands: Any) -> None:
    """Add the `run` subcommand."""
    parser = commands.add_parser("run", help="simulate a scenario and record its log")
    parser.add_argument(
        "--floor",
        "--scenario",
        dest="scenario",
        default="lab",
        help="a shipped scenario (lab) or a scenario TOML file",
    )
    parser.add_argument("--strategy", default="stap", help=f"one of {', '.join(strategy_names())}")
    parser.add_argument(
        "--queues", default="", help=f"one of {', '.join(QUEUES)} (default: the strategy's)"
    )
    parser.add_argument("--allocator", default="nearest", help=f"one of {', '.join(ALLOCATORS)}")
    parser.add_argument(
        "--priority",
        default="fixed",
        help="FPSP's priority scheme: fixed (by carrier id, the report's), "
        "shortest-remaining, promote-on-fail",
    )
    parser.add_argument("--carriers", type=int, help="number of carriers (default: the scenario's)")
    parser.add_argument(
        "--profile",
        help="how close to the real lab: ideal, lab, or a profile TOML file (default: the "
        "scenario's `profile`, else ideal) "
        "(spice.profiles: localisation drift, DWB follower, body, operator, defects, spread)",
    )
    parser.add_argument(
        "--duration",
        type=seconds,
        default=600.0,
        metavar="S",
        help="seconds of run time after the last carrier was switched on (default 600)",
    )
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument(
        "--pace",
        choices=("fast", "realtime"),
        default="fast",
        help="fast: as fast as possible; realtime: paced to the wall clock",
    )
    parser.add_argument("-o", "--output", required=True, help="the log to write (.mcap)")
    parser.add_argument("--force", action="store_true", help="replace the log if it exists")
    parser.add_argument(
        "--no-scene",
        dest="scene",
        action="store_false",
        help="leave out the viewer channels (/scene/...: floor, frames and scene for Foxglove)",
    )
    parser.add_argument(
        "--live",
        type=address,
        metavar="[HOST:]PORT",
        help="with --pace realtime: serve the run while it happens over the Foxglove "
        "WebSocket protocol (Foxglove: Open connection, ws://HOST:PORT); HOST defaults to "
        "127.0.0.1, this machine only",
    )
    parser.add_argument(
        "--fleet", choices=("sim", "ros2"), default="sim",
        help="sim: the diff-drive simulator; ros2: real (or virtual, spice robots serve) "
        "PolyBots over DDS, their poses from /tf, commands on /<robot>/cmd_vel, in real time",
    )  # fmt: skip
    add_robot_options(parser)
    parser.add_argument(
        "--period-ms", type=int, metavar="MS",
        help="the control period (default 100 ms; with --fleet ros2, 20 ms: a pose is acted "
        "on within 20 ms of its arrival, at most)",
    )  # fmt: skip
    parser.add_argument(
        "--pose-topic", default="/tf", metavar="TOPIC",
        help="with --fleet ros2: the tf2_msgs/TFMessage topic of the robots' poses "
        "(map -> <robot>_base_link; default /tf)",
    )  # fmt: skip
    parser.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    from spice.kernel.config import RunConfig
    from spice.runtime.simulation import simulate
    from spice.scenario import load_scenario

    config = RunConfig(
        scenario=args.scenario,
        strategy=args.strategy,
        queues=args.queues,
        allocator=args.allocator,
        priority=args.priority,
        carriers=args.carriers,
        duration_s=args.duration,
        seed=args.seed,
        profile=args.profile or load_scenario(args.scenario).profile or "ideal",
        period_ms=args.period_ms or (_ROBOT_PERIOD_MS if args.fleet == "ros2" else 100),
    )
    config.check()
    if args.fleet == "ros2":
        return _run_robots(args, config)
    if args.live is not None and args.pace != "realtime":
        raise UsageError(
            "run: --live serves a run as it happens and needs --pace realtime "
            "(to watch a recorded run, use spice view RUN.mcap)"
        )
    out = Path(args.output)
    out.parent.mkdir(parents=True, exist_ok=True)
    server = None if args.live is None else _serve(*args.live)
    try:
        result = simulate(
            config, out, overwrite=args.force, realtime=args.pace == "realtime",
            scene=args.scene, serve=server,
        )  # fmt: skip
    except KeyboardInterrupt:
        if server is None:
            raise
        print(f"stopped: the log {out} is closed and readable up to here", file=sys.stderr)
        return 130
    finally:
        if server is not None:
            server.stop()
    run_s = result.end_ns / 1e9
    print(
        f"wrote {result.events} events to {out}: {run_s:.1f} s of run time "
        f"in {result.wall_s:.2f} s ({run_s / max(result.wall_s, 1e-9):.0f}x real time)"
    )
    return 0


def _serve(host: str, port: int) -> LiveServer:
    from spice.live import LiveServer

    server = LiveServer(host, port, name="spice run")
    print(f"serving the run live at {server.url} (Foxglove: Open connection, Foxglove WebSocket)")
    app = server.app_url()
    if app is not None:
        print(f"  or open {app}")
    sys.stdout.flush()
    return server


def _run_robots(args: argparse.Namespace, config: Any) -> int:
    """`spice run --fleet ros2`: the live system on robots over DDS."""
    import dataclasses

    from spice.robots.bridge import RobotBridge
    from spice.runtime.assemble import scenario_of
    from spice.runtime.robots import run_robots

    if args.live is not None:
        raise UsageError("run: --live is for simulated runs; watch a robot run in Foxglove "
                         "through the robots' own topics")  # fmt: skip
    config = dataclasses.replace(config, fleet="ros2", redo_lost=True)
    if args.carriers is None and args.robots is not None:
        config = dataclasses.replace(config, carriers=len(names_of(args.robots)))
    ids = scenario_of(config).carriers.ids
    names = robot_map(ids, args.robots)
    out = Path(args.output)
    out.parent.mkdir(parents=True, exist_ok=True)
    bridge = RobotBridge(names, domain_of(args), interface=args.interface,
                         pose_topic=args.pose_topic)  # fmt: skip
    print(f"driving {len(names)} robots ({', '.join(names.values())}) on DDS domain "
          f"{domain_of(args)} for {config.duration_s:g} s; Ctrl-C stops", flush=True)  # fmt: skip
    warned: list[int] = []

    def progress(t_ns: int, end_ns: int) -> None:
        # Once, 5 s in: a robot not heard from is most often on another domain or network.
        if warned or t_ns < _WAIT_NS:
            return
        warned.append(t_ns)
        missing = [names[c] for c in names if c not in bridge.seen()]
        if missing:
            print(f"no pose yet from {', '.join(missing)} (map -> <robot>_base_link on "
                  f"{args.pose_topic}, DDS domain {domain_of(args)}); still waiting",
                  file=sys.stderr, flush=True)  # fmt: skip

    result = run_robots(
        config, out, bridge, overwrite=args.force, scene=args.scene, progress=progress
    )
    heard = len(bridge.seen())
    if heard < len(names):
        print(f"note: {len(names) - heard} of {len(names)} robots never sent a pose",
              file=sys.stderr)  # fmt: skip
    print(
        f"wrote {result.events} events to {out}: {result.end_ns / 1e9:.1f} s with the robots, "
        f"{bridge.commands} commands sent, {bridge.ignored} other transforms ignored, "
        f"{bridge.superseded} poses superseded within a period"
    )
    return 0
