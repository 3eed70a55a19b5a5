"""Real poses made to fit a strategy: where the lab had to put a robot for the planner to run.

A real carrier stands wherever it stopped; a simulated one must stand where
its strategy can start from. STAP plans on 0.5 m cells: a carrier must be on
a free cell of the grid its next plan uses (a lane only while it is called
in), one carrier per cell, the way the lab moved every pose onto cells
(report 5.3). A path planner needs the carrier clear of walls and of every
gantry but the one it was called into. A pose that fits is kept as it is; one
that does not goes to the nearest one that does (a STAP cell's centre; for a
path planner, the nearest free parking spot or, inside a workstation, its
own pose for the carrier's stage), and the move is returned with its reason,
for the run to log. None that fits is a `LogError` naming the carrier, the
pose and why.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Literal

from spice.errors import LogError
from spice.fleets.obstacles import Obstacles
from spice.floor import WorkstationGeometry
from spice.kernel.strategies import Site
from spice.traffic.model import Cell
from spice.traffic.stap.layout import StapLayout
from spice.traffic.stap.strategy import layout_of

__all__ = ["Fitted", "PoseFitter", "Where"]

Where = Literal["floor", "enter", "processing", "exit"]
"""Where the carrier stands in its workstation visit: on the open floor, or inside one."""

#: Two fitted carriers closer than this would touch (two PolyBot radii and a margin).
_APART = 0.8


@dataclass(frozen=True)
class Fitted:
    """A pose as placed, and why it was moved (empty when it was kept)."""

    x: float
    y: float
    theta: float
    moved: str = ""


class PoseFitter:
    """Places carriers one at a time on `site` for a strategy, each clear of those before."""

    def __init__(self, site: Site, obstacles: Obstacles, stepped: bool) -> None:
        self.site = site
        self.obstacles = obstacles
        self.layout: StapLayout | None = layout_of(site) if stepped else None
        self.taken: set[Cell] = set()
        self.placed: list[tuple[float, float]] = []

    def fit(
        self,
        carrier: str,
        pose: tuple[float, float, float],
        where: Where = "floor",
        workstation: str | None = None,
        context: str = "",
    ) -> Fitted:
        """The pose `carrier` is placed at; LogError (prefixed by `context`) if none fits."""
        x, y, theta = pose
        if not all(math.isfinite(v) for v in pose):
            raise LogError(f"{context}{carrier}: its pose {pose} is not a number; cannot place it")
        fitted = (
            self._cell(carrier, x, y, theta, where, workstation, context)
            if self.layout is not None
            else self._path(carrier, x, y, theta, where, workstation, context)
        )
        self.placed.append((fitted.x, fitted.y))
        return fitted

    # -- STAP ----------------------------------------------------------------

    def _cell(
        self,
        carrier: str,
        x: float,
        y: float,
        theta: float,
        where: Where,
        ws: str | None,
        context: str,
    ) -> Fitted:
        layout = self.layout
        assert layout is not None
        here = layout.cell_of(x, y)
        allowed = self._allowed(where, ws)
        if here in allowed and here not in self.taken:
            self.taken.add(here)
            return Fitted(x, y, theta)
        free = [c for c in allowed if c not in self.taken]
        if not free:
            raise LogError(
                f"{context}{carrier} at ({x:.2f}, {y:.2f}): no free STAP cell is left for it "
                f"({_place(where, ws)}); cannot continue the run"
            )
        best = min(free, key=lambda c: (_dist(layout.centre(c), (x, y)), c))
        self.taken.add(best)
        cx, cy = layout.centre(best)
        if not _on_grid(layout, here) or not layout.token_grid.is_free(here):
            why = f"on no free STAP cell ({here} is blocked)"
        elif here in allowed:
            why = f"on STAP cell {here}, another carrier's"
        else:
            why = f"on STAP cell {here}, which is no cell to start from {_place(where, ws)}"
        return Fitted(cx, cy, theta, _moved(x, y, cx, cy, why + f"; to the nearest, {best}"))

    def _allowed(self, where: Where, ws: str | None) -> list[Cell]:
        """The cells a carrier may stand on: its lane part inside a workstation, else the
        cells ordinary plans start from."""
        layout = self.layout
        assert layout is not None
        if where != "floor":
            assert ws is not None
            station = layout.stations[ws]
            k = station.lane.index(station.processing)
            if where == "processing":
                return [station.processing]
            if where == "enter":
                return [station.entry, *station.lane[: k + 1]]
            return [*station.lane[k:], station.exit]
        base = layout.base
        return [c for c in _cells(layout) if base.is_free(c) or c == layout.start]

    # -- path planners -------------------------------------------------------

    def _path(
        self,
        carrier: str,
        x: float,
        y: float,
        theta: float,
        where: Where,
        ws: str | None,
        context: str,
    ) -> Fitted:
        inside = ws if where != "floor" else None
        why = self._blocked(x, y, inside)
        if not why:
            return Fitted(x, y, theta)
        if inside is not None:
            geometry: WorkstationGeometry = self.site.geometry[inside]
            own = {"enter": geometry.entry, "processing": geometry.processing,
                   "exit": geometry.exit}[where]  # fmt: skip
            if not self._blocked(own.x, own.y, inside):
                return Fitted(own.x, own.y, own.theta, _moved(x, y, own.x, own.y,
                              f"{why}; to its {where} pose at {inside}"))  # fmt: skip
        spots = [s for s in self.site.parking if not self._blocked(s[0], s[1], None)]
        if not spots:
            raise LogError(
                f"{context}{carrier} at ({x:.2f}, {y:.2f}): {why}, and no free spot is left "
                "to move it to; cannot continue the run"
            )
        sx, sy = min(spots, key=lambda s: (_dist(s, (x, y)), s))
        return Fitted(sx, sy, theta, _moved(x, y, sx, sy, f"{why}; to the nearest free spot"))

    def _blocked(self, x: float, y: float, inside: str | None) -> str:
        """Why a carrier cannot stand at (x, y), or ''."""
        if not self.site.floor_map.is_free(x, y):
            return "off the free floor"
        hit = self.obstacles.hit(x, y, inside)
        if hit == "wall":
            return "against a wall"
        if hit is not None:
            return f"inside the gantry of {hit}"
        if any(_dist(p, (x, y)) < _APART for p in self.placed):
            return "on another carrier"
        return ""


def _cells(layout: StapLayout) -> Iterable[Cell]:
    grid = layout.token_grid
    cells = ((r, c) for r in range(grid.height) for c in range(grid.width))
    return (cell for cell in cells if grid.is_free(cell))


def _on_grid(layout: StapLayout, cell: Cell) -> bool:
    return layout.token_grid.contains(cell)


def _place(where: Where, ws: str | None) -> str:
    return "on the open floor" if where == "floor" else f"for its {where} at {ws}"


def _dist(a: tuple[float, float], b: tuple[float, float]) -> float:
    return math.hypot(a[0] - b[0], a[1] - b[1])


def _moved(x: float, y: float, nx: float, ny: float, why: str) -> str:
    return f"({x:.2f}, {y:.2f}) {why}, ({nx:.2f}, {ny:.2f}), {_dist((x, y), (nx, ny)):.2f} m away"
