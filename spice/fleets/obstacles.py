"""The static world as a carrier's body meets it: the walls of the fine map and the gantries.

A workstation's gantry footprint is solid to every carrier but the one it
called in (the simulator keeps which, `inside`). Gantries stop carriers but
were virtual in the report's tests, so only walls make contacts. The body is a
disc of the carrier's radius around the point asked about: the simulator asks
about the body's centre (`spice.profiles.Body`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from spice.floor.discs import disc_hits_polygon
from spice.sim.kinematics import BodyState
from spice.sim.world import StaticWorld

__all__ = ["Obstacles", "World"]


@dataclass(frozen=True)
class World:
    """The static world the carriers move in: walls of the fine map and workstation gantries.

    A gantry's 1 m footprint is solid to every carrier but the one it called
    in, from the call until that carrier is clear of it after its exit.
    """

    blocked: npt.NDArray[np.bool_]
    resolution: float
    origin: tuple[float, float]
    footprints: tuple[tuple[str, npt.NDArray[np.float64]], ...] = ()
    """(workstation id, 4 x 2 corners), sorted by id."""


class Obstacles:
    """Which wall or gantry a disc of `radius` at a point touches."""

    def __init__(self, world: World, radius: float, clearance: float) -> None:
        """`clearance`: the margin of the second, wider check (a carrier clear of a wall)."""
        self.radius = radius
        # Precomputed disc-versus-walls tables: the check runs twice per carrier and tick.
        self._walls = StaticWorld(world.blocked, world.resolution, world.origin, radius)
        self._near = StaticWorld(world.blocked, world.resolution, world.origin, radius + clearance)
        self._gantries = [
            (ws, float(c[:, 0].mean()), float(c[:, 1].mean()), c.tolist())
            for ws, c in world.footprints
        ]

    def hit(self, x: float, y: float, inside: str | None, margin: float = 0.0) -> str | None:
        """`wall`, a workstation id whose gantry is solid to the carrier, or None.

        `inside` is the workstation that called the carrier in, whose gantry is
        open to it; `margin` (0 or the clearance) widens the disc.
        """
        if (self._near if margin else self._walls).hits(x, y):
            return "wall"
        return self.gantry(x, y, inside, margin)

    def gantry(
        self, x: float, y: float, inside: str | None, margin: float, own: bool = False
    ) -> str | None:
        """The gantry a disc at (x, y) touches: others' only, or only its own with `own`."""
        r = self.radius + margin
        reach = (0.5 * math.sqrt(2.0) + r) ** 2  # a gantry's corner radius plus the disc
        for ws, cx, cy, corners in self._gantries:
            if (ws == inside) != own or (x - cx) ** 2 + (y - cy) ** 2 > reach:
                continue
            if disc_hits_polygon(x, y, r, corners):
                return ws
        return None

    def along_walls(self, inside: str | None, prev: BodyState, proposed: BodyState) -> BodyState:
        """A move into a wall keeps its part along the wall (x or y alone), if that is free.

        The maps are ragged: a carrier off its cell centre scrapes a wall and
        slides along it, as a real one would, instead of sticking to it.
        """
        if self.hit(proposed.x, proposed.y, inside) is None:
            return proposed
        dx, dy = proposed.x - prev.x, proposed.y - prev.y
        tries = ((dx, 0.0), (0.0, dy)) if abs(dx) >= abs(dy) else ((0.0, dy), (dx, 0.0))
        for mx, my in tries:
            if (mx or my) and self.hit(prev.x + mx, prev.y + my, inside) is None:
                return BodyState(
                    prev.x + mx, prev.y + my, proposed.theta, proposed.v, proposed.omega
                )
        return proposed
