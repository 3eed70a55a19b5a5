"""Workstation gantry, footprint and static queue points (report 3.3.2, 3.5)."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from spice.floor import (
    CARRIER_RADIUS,
    MIN_QUEUE_GAP,
    OccupancyMap,
    footprint_clearance,
    inflate,
    point_in_polygon,
    polygon_area,
    workstation_geometry,
)
from spice.scenario import load_scenario


def test_heading_zero() -> None:
    geometry = workstation_geometry(2.5, 4.0, 0.0, "left")
    assert (geometry.entry.x, geometry.entry.y, geometry.entry.theta) == (2.0, 4.0, 0.0)
    assert (geometry.processing.x, geometry.processing.y) == (2.5, 4.0)
    assert (geometry.exit.x, geometry.exit.y, geometry.exit.theta) == (3.0, 4.0, 0.0)
    np.testing.assert_allclose(geometry.footprint, [[2, 3.5], [3, 3.5], [3, 4.5], [2, 4.5]])
    up, down = math.pi / 2, -math.pi / 2
    left = [(p.x, p.y, p.theta) for p in geometry.queue_points]
    np.testing.assert_allclose(left, [(1.9, 4.75, up), (2.5, 4.75, up), (3.1, 4.75, up)])
    right = workstation_geometry(2.5, 4.0, 0.0, "right").queue_points
    np.testing.assert_allclose(
        [(p.x, p.y, p.theta) for p in right],
        [(1.9, 3.25, down), (2.5, 3.25, down), (3.1, 3.25, down)],
    )


@given(
    x=st.floats(-10, 10),
    y=st.floats(-10, 10),
    heading=st.floats(-math.pi, math.pi),
    side=st.sampled_from(["left", "right"]),
)
def test_geometry_in_the_workstation_frame(x: float, y: float, heading: float, side: str) -> None:
    geometry = workstation_geometry(x, y, heading, side)  # type: ignore[arg-type]
    along = np.array([math.cos(heading), math.sin(heading)])
    across = np.array([-along[1], along[0]]) * (1 if side == "left" else -1)
    entry = np.array([geometry.entry.x, geometry.entry.y])
    exit_ = np.array([geometry.exit.x, geometry.exit.y])
    np.testing.assert_allclose(exit_ - entry, along, atol=1e-9)
    assert math.isclose(polygon_area(geometry.footprint), 1.0)
    queue = np.array([[p.x, p.y] for p in geometry.queue_points])
    relative = queue - [x, y]
    np.testing.assert_allclose(relative @ across, [0.75] * 3, atol=1e-9)
    np.testing.assert_allclose(relative @ along, [-0.6, 0.0, 0.6], atol=1e-9)
    for point in geometry.queue_points:
        # Facing away from the workstation, all three parallel.
        facing = np.array([math.cos(point.theta), math.sin(point.theta)])
        np.testing.assert_allclose(facing, across, atol=1e-9)
    clearances = [footprint_clearance(geometry, p.x, p.y) for p in geometry.queue_points]
    corner = math.hypot(0.1, 0.25)  # the outer two are 0.1 m past the gantry's ends
    np.testing.assert_allclose(clearances, [corner, 0.25, corner], atol=1e-9)
    assert footprint_clearance(geometry, x, y) == 0.0


def test_bad_side_is_refused() -> None:
    with pytest.raises(ValueError, match="queue_side"):
        workstation_geometry(0, 0, 0, "up")  # type: ignore[arg-type]


def test_lab_queue_points_are_apart_off_footprints_and_free(lab_map: OccupancyMap) -> None:
    """The shipped lab layout: the static queues of report 3.5 fit the room."""
    scenario = load_scenario("lab")
    geometries = {s.id: s.geometry() for s in scenario.workstations}
    points = [(ws, p) for ws, g in geometries.items() for p in g.queue_points]
    assert len(points) == 12
    for (_, a), (_, b) in itertools.combinations(points, 2):
        assert math.hypot(a.x - b.x, a.y - b.y) >= MIN_QUEUE_GAP
    blocked = inflate(lab_map, CARRIER_RADIUS)
    xs = np.array([p.x for _, p in points])
    ys = np.array([p.y for _, p in points])
    assert lab_map.in_bounds(xs, ys).all()
    assert not lab_map.sample(blocked, xs, ys).any()
    for geometry in geometries.values():
        assert not point_in_polygon(xs, ys, geometry.footprint).any()
        for x, y in zip(xs, ys, strict=True):
            assert footprint_clearance(geometry, x, y) >= CARRIER_RADIUS
