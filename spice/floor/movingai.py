"""Floors in the MovingAI grid format: the multi-agent path-finding benchmark maps.

The benchmark (Sturtevant, "Benchmarks for Grid-Based Pathfinding", 2012; the MAPF
benchmark of Stern et al., 2019) stores a map as a small text header and one line
per row, the first line the top of the map::

    type octile
    height 4
    width 6
    map
    ......
    .@@...
    ...T..
    ......

`.`, `G` and `S` are passable, `@`, `O`, `T` (trees) and `W` (water, which ground
units cannot enter) are not. The format has no scale: a cell is one agent's room,
so each becomes a square of `cell_m` (0.5 m: one STAP cell), drawn at `resolution`
metres per pixel (0.05 m, the lab map's) so that costmaps and contacts see the same
detail as on the lab floor. The map's lower left corner lies at the origin.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from spice.errors import ConfigError
from spice.floor.occupancy import FREE, OCCUPIED, OccupancyMap, load_map_server

__all__ = ["load_map", "load_movingai"]

_PASSABLE = frozenset(".GS")
_BLOCKED = frozenset("@OTW")


def load_map(path: str | Path) -> OccupancyMap:
    """A floor map: a MovingAI grid for a `.map` file, else a `map_server` YAML + PGM."""
    if Path(path).suffix == ".map":
        return load_movingai(path)
    return load_map_server(path)


def load_movingai(path: str | Path, cell_m: float = 0.5, resolution: float = 0.05) -> OccupancyMap:
    """Read a MovingAI `.map` file as an occupancy map (module docstring).

    `cell_m` must be a whole number of `resolution`s. Every problem raises one
    ConfigError naming the file, the line and what was expected.
    """
    where = Path(path)
    scale = round(cell_m / resolution)
    if scale < 1 or abs(scale * resolution - cell_m) > 1e-9:
        raise ConfigError(f"{where}: cell_m {cell_m} is not a whole number of {resolution} m")
    try:
        lines = where.read_text(encoding="ascii").splitlines()
    except (OSError, UnicodeDecodeError) as err:
        reason = err.strerror if isinstance(err, OSError) else "not ASCII text"
        raise ConfigError(f"{where}: cannot read the MovingAI map ({reason}).") from err
    header: dict[str, str] = {}
    for number, line in enumerate(lines, 1):
        key, _, value = line.strip().partition(" ")
        if key == "map":
            rows = _rows(where, lines[number:], number, header)
            break
        if key not in ("type", "height", "width"):
            raise ConfigError(
                f"{where}: line {number}: {line.strip()!r} is not a header line "
                "(expected type, height, width, then map)"
            )
        header[key] = value.strip()
    else:
        raise ConfigError(f"{where}: has no 'map' line (a MovingAI map's grid follows one)")
    blocked = np.array([[ch in _BLOCKED for ch in row] for row in rows], dtype=bool)
    cells = np.where(blocked, OCCUPIED, FREE).astype(np.int8)
    pixels = np.repeat(np.repeat(cells[::-1], scale, axis=0), scale, axis=1)
    return OccupancyMap(pixels, resolution, (0.0, 0.0, 0.0), source=str(where))


def _rows(where: Path, body: list[str], after: int, header: dict[str, str]) -> list[str]:
    """The grid's rows, checked against the header's height and width."""
    size = {}
    for key in ("height", "width"):
        text = header.get(key)
        if text is None or not text.isdigit() or int(text) < 1:
            raise ConfigError(f"{where}: {key}: {text!r} is not a positive whole number")
        size[key] = int(text)
    rows = [line.rstrip("\r\n") for line in body]
    while rows and not rows[-1].strip():
        rows.pop()
    if len(rows) != size["height"]:
        raise ConfigError(f"{where}: height: {size['height']}, but the map has {len(rows)} rows")
    for k, row in enumerate(rows):
        number = after + k + 1
        if len(row) != size["width"]:
            raise ConfigError(
                f"{where}: line {number}: {len(row)} cells, expected width {size['width']}"
            )
        bad = sorted(set(row) - _PASSABLE - _BLOCKED)
        if bad:
            raise ConfigError(
                f"{where}: line {number}: {bad[0]!r} is not a MovingAI terrain "
                "(expected one of . G S @ O T W)"
            )
    return rows
