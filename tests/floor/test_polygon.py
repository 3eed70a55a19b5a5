"""Point-in-polygon against an independent oracle, and the free-space outline."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st
from scipy import ndimage

from spice.floor import (
    FREE,
    OccupancyMap,
    PlannerGrid,
    free_space_polygon,
    grid_from_map,
    outline,
    point_in_polygon,
    polygon_area,
)


def winding_number(x: float, y: float, vertices: np.ndarray) -> int:
    """Brute force: add up the angles the edges subtend at the point (no ray casting)."""
    total = 0.0
    for (ax, ay), (bx, by) in zip(vertices, np.roll(vertices, -1, axis=0), strict=True):
        a = math.atan2(ay - y, ax - x)
        b = math.atan2(by - y, bx - x)
        total += math.remainder(b - a, math.tau)
    return round(total / math.tau)


def distance_to_boundary(x: float, y: float, vertices: np.ndarray) -> float:
    best = math.inf
    for a, b in zip(vertices, np.roll(vertices, -1, axis=0), strict=True):
        ab, ap = b - a, np.array([x, y]) - a
        t = min(max(float(np.dot(ap, ab) / max(np.dot(ab, ab), 1e-300)), 0.0), 1.0)
        best = min(best, float(np.hypot(*(ap - t * ab))))
    return best


@st.composite
def star_polygons(draw: st.DrawFn) -> np.ndarray:
    """Simple polygons: random radii at sorted random angles around a random centre."""
    n = draw(st.integers(3, 12))
    angles = sorted(draw(st.lists(st.floats(0, math.tau), min_size=n, max_size=n, unique=True)))
    gaps = [b - a for a, b in zip(angles, [*angles[1:], angles[0] + math.tau], strict=True)]
    # Every sector under pi keeps the centre inside and the edges from crossing.
    assume(min(gaps) > 1e-3 and max(gaps) < math.pi - 1e-3)
    radii = draw(st.lists(st.floats(0.2, 5.0), min_size=n, max_size=n))
    cx, cy = draw(st.floats(-10, 10)), draw(st.floats(-10, 10))
    return np.array(
        [[cx + r * math.cos(t), cy + r * math.sin(t)] for t, r in zip(angles, radii, strict=True)]
    )


@given(
    star_polygons(),
    st.lists(st.tuples(st.floats(-16, 16), st.floats(-16, 16)), min_size=1, max_size=20),
)
def test_point_in_polygon_matches_the_winding_number(
    poly: np.ndarray, points: list[tuple[float, float]]
) -> None:
    xs = np.array([p[0] for p in points])
    ys = np.array([p[1] for p in points])
    inside = point_in_polygon(xs, ys, poly)
    for x, y, got in zip(xs, ys, inside, strict=True):
        if distance_to_boundary(x, y, poly) < 1e-6:
            continue  # on the edge PNPOLY may go either way
        assert got == (winding_number(x, y, poly) != 0)


def test_point_in_polygon_broadcasts() -> None:
    square = [(0, 0), (1, 0), (1, 1), (0, 1)]
    x, y = np.meshgrid(np.linspace(-0.25, 1.25, 4), np.linspace(-0.25, 1.25, 4))
    inside = point_in_polygon(x, y, square)
    assert inside.shape == (4, 4)
    assert inside.sum() == 4 and inside[1:3, 1:3].all()  # the points at 0.25 and 0.75
    assert point_in_polygon(0.5, 0.5, square)
    with pytest.raises(ValueError, match="N x 2"):
        point_in_polygon(0, 0, [(0, 0), (1, 1)])


def test_outline_of_the_reference_grid_is_the_l(lab_grid_map: OccupancyMap) -> None:
    grid = grid_from_map(lab_grid_map)
    poly = outline(grid.free, grid)
    # The L-shaped room with the furniture notch at the bottom, counter-clockwise.
    assert poly.tolist() == [
        [0.5, 0.5], [1.5, 0.5], [1.5, 1.0], [2.5, 1.0], [2.5, 0.5], [4.5, 0.5],
        [4.5, 3.5], [9.0, 3.5], [9.0, 6.0], [0.5, 6.0],
    ]  # fmt: skip
    assert polygon_area(poly) == 0.25 * grid.free.sum()


@pytest.mark.parametrize("source", ["fine", "grid"])
def test_outline_contains_exactly_the_filled_region(
    lab_map: OccupancyMap, lab_grid_map: OccupancyMap, source: str
) -> None:
    frame = lab_map if source == "fine" else grid_from_map(lab_grid_map)
    region = lab_map.data == FREE if source == "fine" else grid_from_map(lab_grid_map).free
    poly = outline(region, frame)
    iy, ix = np.indices(region.shape)
    x, y = frame.cell_to_world(ix, iy)
    inside = point_in_polygon(x, y, poly)
    # Every free cell of the room is inside; what is inside and not free is furniture/specks.
    labels, _ = ndimage.label(region)
    room = labels == np.argmax(np.bincount(labels.ravel())[1:]) + 1
    np.testing.assert_array_equal(inside, ndimage.binary_fill_holes(room))
    assert math.isclose(polygon_area(poly), inside.sum() * frame.resolution**2)


def test_free_space_polygon_of_the_lab(lab_map: OccupancyMap) -> None:
    poly = free_space_polygon(lab_map)
    assert polygon_area(poly) > 0  # counter-clockwise
    # Every workstation centre and the start pose of lab.toml are on the floor ...
    points = np.array([[7.0, 4.0], [5.0, 4.0], [2.5, 2.5], [2.5, 4.0], [4.25, 1.25]])
    assert point_in_polygon(points[:, 0], points[:, 1], poly).all()
    # ... and the unmapped space beyond the L's inner corner and the walls is not.
    assert not point_in_polygon([7.0, 0.2, 9.4], [1.5, 3.0, 6.2], poly).any()


def test_outline_of_nothing_is_refused() -> None:
    grid = PlannerGrid(np.zeros((3, 3), dtype=np.bool_), 0.5)
    with pytest.raises(ValueError, match="no cells"):
        outline(grid.free, grid)
