"""Parametric warehouse floors: storage aisles, a production area, a holding area.

The lab has one workstation of each type and room for about 20 carriers; research
on swarm production at scale needs floors that are bigger and have several
workstations of each type, so the workstation allocator has something to choose.
`warehouse` draws one, from the bottom of the floor up:

- a **holding area** along the bottom wall: the carriers' start poses, one per
  carrier on a 1 m lattice, so the whole fleet can be switched on at once (each
  start pose 1 m from the next: the operator switches a carrier on only when no
  other stands within 1 m of its pose);
- a **production area**: `stations_per_type` workstations of each of the four
  types, in rows facing +x (their queue points on the left, +y), the types
  interleaved so that every type stands in several places;
- a **storage area** along the top wall: rows of racks (solid blocks) with
  aisles between them and round them, open floor the carriers may use.

Every coordinate is a multiple of 0.5 m (STAP's cell) and the map is drawn at
0.1 m per pixel. The floor holds as many carriers as it has start poses
(`GeneratedFloor.capacity`), and a scenario of it says so (`[[starts]]`).
`write_floor` writes the map (`map_server` YAML and PGM) and the scenario TOML.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt

from spice.errors import ConfigError
from spice.floor._frame import Pose2D

__all__ = ["GeneratedFloor", "WarehouseSpec", "warehouse", "write_floor"]

RESOLUTION = 0.1
_TYPES = ("back_cover", "drill", "fuses", "lid")
_WALL = 0.5
_HOLDING_DEPTH = 4.0
_STATION_PITCH_X = 4.0
_STATION_PITCH_Y = 4.0
_STORAGE_DEPTH = 7.0
_RACK = (4.0, 1.0)  # length along x, depth along y
_RACK_GAP = 2.0


@dataclass(frozen=True, slots=True)
class WarehouseSpec:
    """The parameters of a generated warehouse floor (sizes in metres)."""

    width_m: float = 32.0
    stations_per_type: int = 3
    rack_rows: int = 2
    carriers: int = 100
    """The scenario's default fleet (a run's `--carriers` may ask for up to `capacity`)."""
    name: str = "warehouse"
    orders_per_min: float | None = None
    """An order stream of this many orders a minute (`[orders]`); None: the lab's cycle."""

    def check(self) -> None:
        """ConfigError naming the first parameter out of range."""
        if not (12.0 <= self.width_m <= 500.0) or (self.width_m * 2) % 1:
            raise ConfigError(f"--width {self.width_m:g}: expected 12 to 500 m, in 0.5 m steps")
        if not 1 <= self.stations_per_type <= 50:
            raise ConfigError(f"--stations {self.stations_per_type}: expected 1 to 50 per type")
        if not 0 <= self.rack_rows <= 20:
            raise ConfigError(f"--rack-rows {self.rack_rows}: expected 0 to 20")
        if self.carriers < 1:
            raise ConfigError(f"--carriers {self.carriers}: expected 1 or more")
        if self.orders_per_min is not None and not 0 < self.orders_per_min <= 10_000:
            raise ConfigError(f"--orders-per-min {self.orders_per_min:g}: expected 0 to 10000")


@dataclass(frozen=True)
class GeneratedFloor:
    """A generated floor: its occupancy (True: wall or rack), workstations and start poses."""

    spec: WarehouseSpec
    blocked: npt.NDArray[np.bool_]
    """`blocked[iy, ix]`, row 0 at y = 0 (the map's origin)."""
    workstations: tuple[tuple[str, str, float, float], ...]
    """(id, type, x, y), each facing +x with its queue points on the left."""
    starts: tuple[Pose2D, ...]

    @property
    def capacity(self) -> int:
        """How many carriers the floor holds: one per start pose."""
        return len(self.starts)

    @property
    def size_m(self) -> tuple[float, float]:
        """(width, depth) in metres."""
        return (self.blocked.shape[1] * RESOLUTION, self.blocked.shape[0] * RESOLUTION)


def warehouse(spec: WarehouseSpec | None = None) -> GeneratedFloor:
    """The warehouse floor `spec` describes (module docstring); None: the defaults."""
    spec = WarehouseSpec() if spec is None else spec
    spec.check()
    width = spec.width_m
    columns = int((width - 2 * _WALL - 2.0) // _STATION_PITCH_X)
    rows = math.ceil(4 * spec.stations_per_type / columns)
    if columns < 1:
        raise ConfigError(f"--width {width:g}: too narrow for a workstation")
    production = rows * _STATION_PITCH_Y + 1.0
    storage = max(_STORAGE_DEPTH, 3.0 * spec.rack_rows + 1.0) if spec.rack_rows else 0.0
    depth = _WALL + _HOLDING_DEPTH + production + storage + _WALL
    blocked = np.zeros((round(depth / RESOLUTION), round(width / RESOLUTION)), dtype=bool)
    wall = round(_WALL / RESOLUTION)
    blocked[:wall, :] = blocked[-wall:, :] = blocked[:, :wall] = blocked[:, -wall:] = True

    # The row nearest the workstations first: each carrier switched on leaves its pose
    # away from the poses of those still to come.
    starts = [
        Pose2D(float(x) + 0.25, float(y) + 0.25, math.pi / 2)
        for y in np.arange(_WALL + _HOLDING_DEPTH - 0.5, _WALL, -1.0)
        for x in np.arange(_WALL + 0.5, width - _WALL - 0.5, 1.0)
    ]
    stations = []
    first_y = _WALL + _HOLDING_DEPTH + 1.5
    for k in range(4 * spec.stations_per_type):
        row, column = divmod(k, columns)
        kind = _TYPES[k % 4]
        x = _WALL + 2.0 + _STATION_PITCH_X * column + 1.0
        y = first_y + _STATION_PITCH_Y * row
        stations.append((f"{kind}_{k // 4 + 1}", kind, float(x), float(y)))

    bottom = _WALL + _HOLDING_DEPTH + production + 1.0
    length, deep = _RACK
    for r in range(spec.rack_rows):
        y0 = bottom + 3.0 * r
        x0 = _WALL + 1.0
        while x0 + length <= width - _WALL - 1.0:
            _fill(blocked, x0, y0, x0 + length, y0 + deep)
            x0 += length + _RACK_GAP
    return GeneratedFloor(spec, blocked, tuple(stations), tuple(starts))


def _fill(blocked: npt.NDArray[np.bool_], x0: float, y0: float, x1: float, y1: float) -> None:
    c0, c1 = round(x0 / RESOLUTION), round(x1 / RESOLUTION)
    r0, r1 = round(y0 / RESOLUTION), round(y1 / RESOLUTION)
    blocked[r0:r1, c0:c1] = True


def write_floor(floor: GeneratedFloor, directory: Path, map_dir: Path | None = None) -> Path:
    """Write the floor's map (YAML + PGM, in `map_dir`, default `directory`) and its
    scenario TOML (in `directory`, naming the map relative to itself); returns the
    scenario's path."""
    name = floor.spec.name
    map_dir = directory if map_dir is None else map_dir
    for folder in (directory, map_dir):
        folder.mkdir(parents=True, exist_ok=True)
    height, width = floor.blocked.shape
    pixels = np.where(floor.blocked, 0, 254).astype(np.uint8)[::-1]  # the top row first
    (map_dir / f"{name}.pgm").write_bytes(b"P5\n%d %d\n255\n" % (width, height) + pixels.tobytes())
    map_yaml = map_dir / f"{name}.yaml"
    map_yaml.write_text(
        f"image: {name}.pgm\nmode: trinary\nresolution: {RESOLUTION}\n"
        "origin: [0.0, 0.0, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n",
        encoding="utf-8",
    )
    scenario = directory / f"{name}.toml"
    reference = Path(os.path.relpath(map_yaml, directory)).as_posix()
    scenario.write_text(_scenario_toml(floor, reference), encoding="utf-8")
    return scenario


def _scenario_toml(floor: GeneratedFloor, map_path: str) -> str:
    spec = floor.spec
    w, d = floor.size_m
    carriers = min(spec.carriers, floor.capacity)
    first = floor.starts[0]
    lines = [
        f"# A generated warehouse floor (`spice floor generate`): {w:g} m x {d:g} m,",
        f"# {spec.stations_per_type} workstations of each type, {spec.rack_rows} rows of racks,",
        f"# {floor.capacity} start poses in the holding area along the bottom wall.",
        f'name = "{spec.name}"',
        f'floor = "{map_path}"',
        "",
        "[carriers]",
        f"count = {carriers}",
        'prefix = "carrier"',
        "",
        *(
            [
                "# Orders arrive at random (Poisson), the four variants alike.",
                "[orders]",
                f"rate_per_min = {spec.orders_per_min!r}",
                "",
            ]
            if spec.orders_per_min is not None
            else []
        ),
        "# The shared start pose of protocols that switch carriers on one after another;",
        "# [[starts]] below gives each carrier its own.",
        "[start]",
        f"x = {first.x}",
        f"y = {first.y}",
        f"theta = {first.theta!r}",
    ]
    for ident, kind, x, y in floor.workstations:
        lines += [
            "",
            "[[workstations]]",
            f'id = "{ident}"',
            f'type = "{kind}"',
            f"x = {x}",
            f"y = {y}",
            "heading = 0.0",
            'queue_side = "left"',
        ]
    for pose in floor.starts:
        lines += ["", "[[starts]]", f"x = {pose.x}", f"y = {pose.y}", f"theta = {pose.theta!r}"]
    return "\n".join(lines) + "\n"
