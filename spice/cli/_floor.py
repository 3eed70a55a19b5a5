"""`spice floor generate -o DIR`: a parametric warehouse floor and its scenario."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

__all__ = ["register"]


def register(commands: Any) -> None:
    """Add the `floor` subcommand (`floor generate`)."""
    parser = commands.add_parser("floor", help="generate floors for large fleets")
    actions = parser.add_subparsers(dest="action", required=True, metavar="ACTION")
    generate = actions.add_parser(
        "generate",
        help="write a warehouse floor (map YAML + PGM) and a scenario of it",
        description="Write a warehouse floor: a holding area of start poses along the "
        "bottom wall (one per carrier, 1 m apart), a production area with several "
        "workstations of each type, and storage racks with aisles along the top. The "
        "scenario TOML names the map and gives every carrier its start pose; run it with "
        "`spice run --scenario DIR/NAME.toml`. The built-in `warehouse` scenario is this "
        "with the defaults.",
    )
    generate.add_argument("-o", "--output", required=True, metavar="DIR", help="the folder")
    generate.add_argument("--name", default="warehouse", help="file and scenario name")
    generate.add_argument(
        "--width", type=float, default=32.0, metavar="M", help="floor width (default 32 m)"
    )
    generate.add_argument(
        "--stations",
        type=int,
        default=3,
        metavar="K",
        help="workstations of each of the four types (default 3)",
    )
    generate.add_argument(
        "--rack-rows", type=int, default=2, metavar="N", help="rows of racks (default 2)"
    )
    generate.add_argument(
        "--carriers",
        type=int,
        default=100,
        metavar="N",
        help="the scenario's fleet (default 100, at most the floor's start poses)",
    )
    generate.add_argument(
        "--orders-per-min",
        type=float,
        metavar="R",
        help="orders arriving at random, R a minute, the variants alike (default: none, "
        "every ready carrier gets the next variant as in the lab)",
    )
    generate.set_defaults(func=_generate)


def _generate(args: argparse.Namespace) -> int:
    from spice.errors import ConfigError
    from spice.floor.generate import WarehouseSpec, warehouse, write_floor
    from spice.scenario import load_scenario

    spec = WarehouseSpec(
        args.width, args.stations, args.rack_rows, args.carriers, args.name, args.orders_per_min
    )
    if not args.name.isidentifier() or not args.name.islower():
        raise ConfigError(f"--name {args.name!r}: expected a lower-case name (a-z, 0-9, _)")
    floor = warehouse(spec)
    out = Path(args.output)
    if out.exists() and not out.is_dir():
        raise ConfigError(f"{out}: is not a folder")
    path = write_floor(floor, out)
    load_scenario(str(path))  # the layout checks every scenario file passes
    width, depth = floor.size_m
    print(
        f"wrote {path} and its map: {width:g} m x {depth:g} m, {len(floor.workstations)} "
        f"workstations, {floor.capacity} start poses (the floor holds {floor.capacity} "
        f"carriers; the scenario runs {min(spec.carriers, floor.capacity)})"
    )
    return 0
