"""`spice robots serve`: virtual PolyBots on ROS 2's wire (and `spice run --fleet ros2`'s
robot options)."""

from __future__ import annotations

import argparse
import os
import signal
import sys
from types import FrameType
from typing import Any

from spice.errors import UsageError

__all__ = ["add_robot_options", "domain_of", "names_of", "register", "robot_map"]


def register(commands: Any) -> None:
    """Add the `robots` subcommand."""
    parser = commands.add_parser("robots", help="virtual PolyBots on ROS 2 topics over DDS")
    sub = parser.add_subparsers(dest="robots_command", required=True, metavar="ACTION")
    serve = sub.add_parser(
        "serve",
        help="run N simulated PolyBots on /tf and /<robot>/cmd_vel, as real ones speak",
        description="Run simulated PolyBots, each taking geometry_msgs/Twist on "
        "/<robot>/cmd_vel and publishing map -> <robot>_base_link on /tf at 10 Hz, until "
        "Ctrl-C: what spice run --fleet ros2 drives, without robots.",
    )
    serve.add_argument("--scenario", default="lab", help="the floor they stand on (default lab)")
    serve.add_argument("--carriers", type=int, help="how many (named polybot01, ...)")
    add_robot_options(serve)
    serve.add_argument(
        "--only", metavar="NAME,...",
        help="serve only these of the robots (each at its own start spot): a second process "
        "can serve the rest, and be stopped to lose them",
    )  # fmt: skip
    serve.add_argument("--seed", type=int, default=1, help="seeds their localisation noise")
    serve.add_argument(
        "--latency", type=float, default=0.03, metavar="S",
        help="how old a published pose is (default 0.03 s)",
    )  # fmt: skip
    serve.add_argument(
        "--duration", type=float, metavar="S", help="stop after S seconds (default: Ctrl-C)"
    )
    serve.set_defaults(func=_serve)


def add_robot_options(parser: argparse.ArgumentParser) -> None:
    """The options that name the robots and their DDS domain."""
    parser.add_argument(
        "--domain", type=int, default=None, metavar="N",
        help="the DDS domain (ROS_DOMAIN_ID; default: $ROS_DOMAIN_ID, else 0)",
    )  # fmt: skip
    parser.add_argument(
        "--robots", metavar="NAME,...",
        help="the robots' names, in the carriers' order (default polybot01, polybot02, ...)",
    )  # fmt: skip
    parser.add_argument(
        "--interface", metavar="IF",
        help="the network interface DDS uses (lo: this machine only; default: CycloneDDS's "
        "choice, $CYCLONEDDS_URI included)",
    )  # fmt: skip


def domain_of(args: argparse.Namespace) -> int:
    """--domain, else $ROS_DOMAIN_ID, else 0."""
    if args.domain is not None:
        return int(args.domain)
    value = os.environ.get("ROS_DOMAIN_ID", "0") or "0"
    try:
        return int(value)
    except ValueError:
        raise UsageError(f"ROS_DOMAIN_ID={value!r}: expected a whole number") from None


def names_of(text: str) -> list[str]:
    """The names of a comma-separated option (`--robots`, `--only`), blanks left out."""
    return [name.strip() for name in text.split(",") if name.strip()]


def robot_map(carrier_ids: tuple[str, ...], robots: str | None) -> dict[str, str]:
    """Carrier id -> robot name: `robots` (comma-separated) in order, else the ids."""
    if robots is None:
        return {cid: cid for cid in carrier_ids}
    names = names_of(robots)
    if len(names) != len(carrier_ids):
        raise UsageError(
            f"--robots names {len(names)} robots for {len(carrier_ids)} carriers; expected "
            "one name per carrier (or leave out --carriers)"
        )
    if len(set(names)) != len(names):
        raise UsageError(f"--robots {robots!r}: a robot is named twice")
    for name in names:
        if not name.replace("_", "").isalnum():
            raise UsageError(f"--robots: {name!r} is not a ROS name (letters, digits, _)")
    return dict(zip(carrier_ids, names, strict=True))


def _serve(args: argparse.Namespace) -> int:
    from spice.kernel.config import RunConfig
    from spice.robots.virtual import VirtualRobots, start_spots
    from spice.runtime.assemble import site_of
    from spice.scenario import load_scenario

    count = args.carriers
    if count is None and args.robots is not None:
        count = len(names_of(args.robots))
    scenario = load_scenario(args.scenario)
    site = site_of(RunConfig(scenario=args.scenario, carriers=count or scenario.carriers.count))
    ids = site.scenario.carriers.ids
    names = robot_map(ids, args.robots)
    start = site.scenario.start
    spots = start_spots(site.parking, (start.x, start.y), len(ids))
    if len(spots) < len(ids):
        raise UsageError(f"--carriers {len(ids)}: the floor has room to start {len(spots)}")
    robots = {names[cid]: (x, y, start.theta) for cid, (x, y) in zip(ids, spots, strict=True)}
    if args.only is not None:
        only = names_of(args.only)
        unknown = sorted(set(only) - set(robots))
        if unknown or not only:
            raise UsageError(
                f"--only {args.only!r}: expected names among {', '.join(sorted(robots))}"
            )
        robots = {name: robots[name] for name in only}
    fleet = VirtualRobots(robots, domain_of(args), interface=args.interface, seed=args.seed,
                          latency_s=args.latency)  # fmt: skip

    def stop(signum: int, frame: FrameType | None) -> None:
        fleet.stop()

    signal.signal(signal.SIGINT, stop)
    signal.signal(signal.SIGTERM, stop)
    print(f"serving {len(robots)} virtual PolyBots ({', '.join(sorted(robots))}) on DDS "
          f"domain {domain_of(args)}; Ctrl-C stops", flush=True)  # fmt: skip
    fleet.run(args.duration)
    print(f"stopped: {fleet.commands_taken} commands taken", file=sys.stderr)
    return 0
