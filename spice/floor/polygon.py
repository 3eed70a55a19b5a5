"""Polygons on the floor: point-in-polygon tests and the outline of the free space.

`point_in_polygon` is W. R. Franklin's PNPOLY (crossing number, even-odd
rule), vectorised over the points: one pass per edge, each a numpy expression
over all points at once. Points exactly on an edge may land on either side,
as in PNPOLY.

`outline` traces the boundary of a region of raster cells along the cell
edges, giving a rectilinear polygon. `free_space_polygon` applies it to the
free cells of a map: it keeps the largest 4-connected free region (the room;
SLAM specks of free space outside the walls drop out) and fills its holes
(furniture, specks inside the room), so the result is the room's outer
outline with no holes. Obstacles inside the room are therefore *inside* the
polygon: use the map or the inflated map for those, the polygon only answers
"is this point on the floor at all".
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
from scipy import ndimage

from spice.floor._frame import BoolArray, FloatArray, RasterFrame
from spice.floor.occupancy import FREE, OccupancyMap

__all__ = ["free_space_polygon", "outline", "point_in_polygon", "polygon_area"]

# 4-connectivity: two cells touching only at a corner are not one region.
_CROSS = ndimage.generate_binary_structure(2, 1)


def point_in_polygon(x: npt.ArrayLike, y: npt.ArrayLike, vertices: npt.ArrayLike) -> BoolArray:
    """Whether each point (x, y) lies inside the polygon `vertices` (N x 2, closed implicitly).

    Even-odd rule, so self-intersecting polygons work too; x and y broadcast.
    """
    poly = np.asarray(vertices, dtype=np.float64)
    if poly.ndim != 2 or poly.shape[1] != 2 or len(poly) < 3:
        raise ValueError(f"a polygon needs an N x 2 array of N >= 3 vertices, not {poly.shape}")
    px, py = np.broadcast_arrays(np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64))
    inside = np.zeros(px.shape, dtype=np.bool_)
    for (xi, yi), (xj, yj) in zip(poly, np.roll(poly, 1, axis=0), strict=True):
        straddles = (yi > py) != (yj > py)
        if yi == yj:
            continue  # a horizontal edge never straddles a point's y
        # x of the edge at the point's height; the ray to +x crosses it if the point is left of it.
        x_cross = (xj - xi) * (py - yi) / (yj - yi) + xi
        inside ^= straddles & (px < x_cross)
    return inside


def polygon_area(vertices: npt.ArrayLike) -> float:
    """Signed area (shoelace): positive when the vertices run counter-clockwise."""
    poly = np.asarray(vertices, dtype=np.float64)
    x, y = poly[:, 0], poly[:, 1]
    return float(0.5 * (np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))))


def outline(region: npt.ArrayLike, frame: RasterFrame) -> FloatArray:
    """The outer boundary of `region` (bool, `[iy, ix]`) in world coordinates, N x 2.

    Takes the largest 4-connected component, fills its holes and walks its
    boundary along cell edges, counter-clockwise in raster coordinates (so
    for yaw 0, counter-clockwise in the world). Collinear vertices are
    dropped: every vertex is a corner. Raises ValueError if `region` is empty.
    """
    mask = np.asarray(region, dtype=np.bool_)
    if mask.shape != frame.shape:
        raise ValueError(f"region of shape {mask.shape} does not fit a raster of {frame.shape}")
    cells = _largest_component(mask)
    u, v = _trace(cells)
    x, y = frame.raster_to_world(u, v)
    return np.column_stack([x, y])


def free_space_polygon(omap: OccupancyMap) -> FloatArray:
    """The outline of the map's free space (largest free region, holes filled), N x 2."""
    return outline(omap.data == FREE, omap)


def _largest_component(region: BoolArray) -> BoolArray:
    labels, count = ndimage.label(region, structure=_CROSS)
    if count == 0:
        raise ValueError("the region to outline has no cells")
    sizes = np.bincount(labels.ravel())[1:]
    largest = labels == 1 + int(np.argmax(sizes))
    # Filling holes with a 4-connected background leaves no two cells of the
    # outside touching diagonally across the region, so the boundary is one
    # simple loop and every corner has exactly one way on.
    filled: BoolArray = ndimage.binary_fill_holes(largest, structure=_CROSS)
    return filled


def _trace(cells: BoolArray) -> tuple[FloatArray, FloatArray]:
    """Corner coordinates (u, v) of the boundary loop of a simply connected region."""
    padded = np.pad(cells, 1)
    inner = padded[1:-1, 1:-1]
    starts: list[npt.NDArray[np.int64]] = []
    ends: list[npt.NDArray[np.int64]] = []
    # Directed edges with the region on their left: (neighbour offset, edge start, edge end),
    # offsets and corners in (row, col) = (v, u) order; a cell spans corners (v..v+1, u..u+1).
    sides = (
        ((-1, 0), (0, 0), (0, 1)),  # below: run +u along the bottom
        ((0, 1), (0, 1), (1, 1)),  # right: run +v up the right side
        ((1, 0), (1, 1), (1, 0)),  # above: run -u along the top
        ((0, -1), (1, 0), (0, 0)),  # left: run -v down the left side
    )
    for (dv, du), start, end in sides:
        neighbour = padded[1 + dv : padded.shape[0] - 1 + dv, 1 + du : padded.shape[1] - 1 + du]
        rows, cols = np.nonzero(inner & ~neighbour)
        starts.append(np.column_stack([rows + start[0], cols + start[1]]))
        ends.append(np.column_stack([rows + end[0], cols + end[1]]))
    begin = np.concatenate(starts)
    finish = np.concatenate(ends)
    following = {
        (int(a), int(b)): (int(c), int(d)) for (a, b), (c, d) in zip(begin, finish, strict=True)
    }
    assert len(following) == len(begin), "boundary has a corner with two ways on"
    loop = [min(following)]
    while (step := following[loop[-1]]) != loop[0]:
        loop.append(step)
    assert len(loop) == len(following), "region boundary is more than one loop"
    corners = np.array(loop, dtype=np.float64)
    keep = _turns(corners)
    return corners[keep, 1], corners[keep, 0]


def _turns(corners: FloatArray) -> BoolArray:
    """Mask of the corners where the boundary changes direction."""
    incoming = corners - np.roll(corners, 1, axis=0)
    outgoing = np.roll(corners, -1, axis=0) - corners
    return np.asarray(np.any(incoming != outgoing, axis=1))
