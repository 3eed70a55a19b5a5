"""The static repulsion shared by every workstation's queue field (report 3.5, 4.5.2).

Walls, workstation footprints, entries and exits repel every workstation's
queue points alike (each workstation repels its own points too), so this part
is computed once per floor and each field adds its own attraction.

The report computes repulsion by a grassfire with 4-connectivity over the
valid cells; here distances are exact Euclidean ones (scipy's distance
transform for the map, closed forms for footprints and poses), which a
4-connected grassfire only approximates (it overestimates diagonals by up to
41 %). Unlike that grassfire, a repulsor here also acts across an invalid
strip; with the default Q* that only matters next to thin walls.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from scipy import ndimage

from spice.errors import ConfigError
from spice.floor import FREE, OccupancyMap, RasterFrame, WorkstationGeometry, point_in_polygon
from spice.traffic.queues.params import PARAMS_TABLE, QueueFieldParams
from spice.traffic.queues.potentials import footprint_distances, repulsive

__all__ = ["StaticRepulsion", "static_repulsion"]

FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class StaticRepulsion(RasterFrame):
    """Static U_rep on the field's grid, `values[iy, ix]`, +inf at invalid cells."""

    values: FloatArray
    resolution: float
    origin: tuple[float, float, float]

    @property
    def shape(self) -> tuple[int, int]:
        """(height, width) in cells."""
        return (int(self.values.shape[0]), int(self.values.shape[1]))

    def centres(self) -> tuple[FloatArray, FloatArray]:
        """World x and y of every cell centre, each of the grid's shape."""
        ix, iy = np.meshgrid(np.arange(self.width), np.arange(self.height))
        return self.cell_to_world(ix, iy)


def static_repulsion(
    omap: OccupancyMap,
    polygon: npt.ArrayLike,
    stations: Sequence[WorkstationGeometry],
    params: QueueFieldParams,
) -> StaticRepulsion:
    """Walls, footprints, entries and exits as one array on a grid over `omap`.

    The grid shares the map's origin, its cell is `params.resolution` (not
    finer than the map's). A cell is valid when its centre is inside
    `polygon` and more than the carrier radius from every non-free map cell
    (the rule of `spice.floor.inflate`) and from every footprint.
    """
    if params.resolution < omap.resolution - 1e-12:
        raise ConfigError(
            f"params.{PARAMS_TABLE}.resolution: {params.resolution} m is finer than the "
            f"map's {omap.resolution} m; use {omap.resolution} or more."
        )
    width = max(1, round(omap.width * omap.resolution / params.resolution))
    height = max(1, round(omap.height * omap.resolution / params.resolution))
    grid = StaticRepulsion(np.zeros((height, width)), params.resolution, omap.origin)
    x, y = grid.centres()
    radius = params.carrier_radius
    walls = _wall_distance(omap, x, y) - radius
    valid = point_in_polygon(x, y, polygon) & (walls > 0)
    total = repulsive(walls, params.wall_repulsion, params.wall_influence)
    eta, q_star = params.workstation_repulsion, params.workstation_influence
    for station in stations:
        footprint = footprint_distances(x, y, station) - radius
        valid &= footprint > 0
        total += repulsive(footprint, eta, q_star)
        for pose in (station.entry, station.exit):
            # A carrier entering or leaving stands there: two bodies' worth of clearance.
            gap = np.hypot(x - pose.x, y - pose.y) - 2 * radius
            total += repulsive(gap, eta, q_star)
    values = np.where(valid, total, np.inf)
    values.flags.writeable = False
    return StaticRepulsion(values, params.resolution, omap.origin)


def _wall_distance(omap: OccupancyMap, x: FloatArray, y: FloatArray) -> FloatArray:
    """Distance from each point's map cell centre to the nearest non-free cell centre.

    As in `inflate`, UNKNOWN is an obstacle and so is everything off the map.
    """
    free = np.pad(omap.data == FREE, 1, constant_values=False)
    distance = ndimage.distance_transform_edt(free)[1:-1, 1:-1] * omap.resolution
    ix, iy = omap.world_to_cell(x, y)
    inside = (ix >= 0) & (ix < omap.width) & (iy >= 0) & (iy < omap.height)
    picked = distance[np.clip(iy, 0, omap.height - 1), np.clip(ix, 0, omap.width - 1)]
    return np.asarray(np.where(inside, picked, 0.0))
