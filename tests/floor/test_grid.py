"""Inflation and the planner grid derived from the fine map."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from spice.floor import (
    CARRIER_RADIUS,
    FREE,
    OCCUPIED,
    UNKNOWN,
    OccupancyMap,
    PlannerGrid,
    grid_from_map,
    inflate,
    planner_grid,
)


def test_radius_zero_blocks_exactly_the_non_free_cells(lab_map: OccupancyMap) -> None:
    np.testing.assert_array_equal(inflate(lab_map, 0.0), lab_map.data != FREE)


def test_unknown_and_off_map_count_as_obstacles() -> None:
    data = np.zeros((5, 9), dtype=np.int8)
    data[2, 4] = UNKNOWN
    blocked = inflate(OccupancyMap(data, 0.1), 0.1)
    # The unknown cell and its four neighbours (0.1 m away); the diagonals are 0.14 m away.
    assert blocked[2, 3:6].all() and blocked[1:4, 4].all() and not blocked[1, 3]
    # The border ring is 0.1 m from the (unknown) space beyond the map.
    assert blocked[0].all() and blocked[-1].all() and blocked[:, 0].all()
    assert not blocked[1, 1]


def test_inflation_radius_is_centre_to_centre() -> None:
    # Tall enough that the unknown space beyond the border is out of reach.
    tall = np.zeros((11, 12), dtype=np.int8)
    tall[5, 0] = OCCUPIED
    blocked = inflate(OccupancyMap(tall, 0.05), 0.22)
    # Cells 0.05 .. 0.20 m to the right of the obstacle are blocked, 0.25 m is not.
    assert blocked[5, :5].all() and not blocked[5, 5]


@settings(max_examples=30, deadline=None)
@given(st.floats(0, 1.0), st.floats(0, 1.0))
def test_inflation_is_monotone_in_the_radius(lab_map: OccupancyMap, a: float, b: float) -> None:
    small, large = sorted((a, b))
    assert (inflate(lab_map, small) <= inflate(lab_map, large)).all()


def test_negative_radius_is_refused(lab_map: OccupancyMap) -> None:
    with pytest.raises(ValueError, match="non-negative"):
        inflate(lab_map, -0.1)


def test_planner_grid_shape_and_frame(lab_map: OccupancyMap) -> None:
    grid = planner_grid(lab_map)
    assert grid.shape == (13, 19)
    assert grid.resolution == 0.5
    assert grid.origin == lab_map.origin
    assert tuple(map(float, grid.grid_to_world(8, 2))) == (4.25, 1.25)
    assert tuple(map(int, grid.world_to_grid(4.25, 1.25))) == (8, 2)


@pytest.mark.parametrize(("radius", "differ"), [(CARRIER_RADIUS, 15), (0.10, 7)])
def test_planner_grid_against_the_reference(
    lab_map: OccupancyMap, lab_grid_map: OccupancyMap, radius: float, differ: int
) -> None:
    """The derived grid is within a few cells of a4_lab_grid.pgm (why: grid.py docstring)."""
    derived = planner_grid(lab_map, radius=radius).free
    reference = grid_from_map(lab_grid_map).free
    assert int((derived != reference).sum()) == differ
    if radius == CARRIER_RADIUS:
        # Conservative: every difference is a cell the reference frees and the rule blocks.
        assert not (derived & ~reference).any()


def test_planner_grid_cells_are_safe_for_a_carrier(lab_map: OccupancyMap) -> None:
    grid = planner_grid(lab_map)
    iy, ix = np.nonzero(grid.free)
    x, y = grid.grid_to_world(ix, iy)
    blocked = inflate(lab_map, CARRIER_RADIUS)
    assert lab_map.sample(~blocked, x, y).all()


@given(
    x=st.floats(-5, 15),
    y=st.floats(-5, 15),
    yaw=st.floats(-math.pi, math.pi),
)
def test_grid_transforms_roundtrip(x: float, y: float, yaw: float) -> None:
    grid = PlannerGrid(np.ones((13, 19), dtype=np.bool_), 0.5, (0.3, -0.2, yaw))
    ix, iy = grid.world_to_grid(x, y)
    cx, cy = grid.grid_to_world(ix, iy)
    assert math.hypot(cx - x, cy - y) <= 0.5 * math.sqrt(0.5) + 1e-9
    assert grid.world_to_grid(cx, cy) == (ix, iy)


def test_grid_is_read_only(lab_map: OccupancyMap) -> None:
    grid = planner_grid(lab_map)
    with pytest.raises(ValueError, match="read-only"):
        grid.free[0, 0] = True
    assert not grid.is_free(-1.0, -1.0)
    assert grid.is_free(4.25, 1.25)
