"""The FPSP costmap: walls, inflation, workstation footprints and aprons (report 4.4.4, 4.5.1)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import ndimage

from spice.floor import (
    APRON_COST,
    CARRIER_RADIUS,
    FREE,
    LETHAL,
    OCCUPIED,
    UNKNOWN,
    Costmap,
    OccupancyMap,
    build_costmap,
    point_in_polygon,
    workstation_geometry,
)
from spice.floor.costmap import COST_SCALING, INFLATION_RADIUS, MAX_NON_LETHAL
from spice.scenario import load_scenario

RES = 0.05


def open_floor(width: int = 80, height: int = 60) -> OccupancyMap:
    """A free rectangle with nothing in it (its edges are walls: the space off the map)."""
    return OccupancyMap(np.zeros((height, width), dtype=np.int8), RES)


def cell_centres(costmap: Costmap) -> tuple[np.ndarray, np.ndarray]:
    return costmap.cell_to_world(*np.meshgrid(np.arange(costmap.width), np.arange(costmap.height)))


def test_non_free_cells_are_lethal_and_the_inscribed_band_too() -> None:
    data = np.zeros((40, 60), dtype=np.int8)
    data[20, 10:50] = OCCUPIED
    data[5, 30] = UNKNOWN
    costmap = build_costmap(OccupancyMap(data, RES))
    assert (costmap.cost[data != FREE] == LETHAL).all()
    # Clearance from a centre to the wall's face is (rows away - 0.5) cells: 0.225 m at 5 rows.
    assert (costmap.cost[16:25, 30] == LETHAL).all()  # 4 rows either side: 0.175 m <= 0.22
    assert costmap.cost[15, 30] < LETHAL and costmap.cost[25, 30] < LETHAL


def test_inflation_follows_nav2_formula_and_ends_at_the_radius() -> None:
    data = np.zeros((40, 80), dtype=np.int8)
    data[:, 0] = OCCUPIED
    costmap = build_costmap(OccupancyMap(data, RES))
    row = costmap.cost[20]
    for ix in range(1, 30):
        clearance = (ix - 0.5) * RES
        if clearance <= CARRIER_RADIUS:
            expected = LETHAL
        elif clearance <= INFLATION_RADIUS:
            expected = math.floor(252 * math.exp(-COST_SCALING * (clearance - CARRIER_RADIUS)))
        else:
            expected = 0
        assert row[ix] == expected, f"cell {ix} at {clearance:.3f} m"


@settings(max_examples=40, deadline=None)
@given(
    st.integers(min_value=0, max_value=2**32 - 1),
    st.floats(min_value=0.0, max_value=0.3),
    st.floats(min_value=0.3, max_value=1.0),
    st.floats(min_value=0.5, max_value=10.0),
)
def test_wall_cost_never_rises_with_clearance(
    seed: int, radius: float, inflation: float, scaling: float
) -> None:
    rng = np.random.default_rng(seed)
    data = np.where(rng.random((30, 40)) < 0.05, OCCUPIED, FREE).astype(np.int8)
    omap = OccupancyMap(data, RES)
    costmap = build_costmap(omap, (), radius, inflation, scaling)
    free = np.pad(data == FREE, 1, constant_values=False)
    clearance = ndimage.distance_transform_edt(free)[1:-1, 1:-1].ravel()
    order = np.argsort(clearance, kind="stable")
    cost = costmap.cost.ravel()[order].astype(int)
    same = np.diff(clearance[order]) == 0
    assert (np.diff(cost)[~same] <= 0).all()
    assert cost.max() == LETHAL
    assert set(np.unique(cost)) <= set(range(MAX_NON_LETHAL + 1)) | {LETHAL}


@settings(max_examples=40, deadline=None)
@given(st.floats(min_value=-math.pi, max_value=math.pi))
def test_footprint_is_lethal_at_any_heading(heading: float) -> None:
    omap = open_floor()
    geometry = workstation_geometry(2.0, 1.5, heading)
    costmap = build_costmap(omap, [geometry])
    x, y = cell_centres(costmap)
    inside = point_in_polygon(x, y, geometry.footprint)
    assert inside.sum() > 300  # about 400 cells of 0.05 m in 1 m^2
    assert (costmap.cost[inside] == LETHAL).all()


def test_aprons_cost_high_before_the_entry_and_after_the_exit() -> None:
    costmap = build_costmap(open_floor(), [workstation_geometry(2.0, 1.5, 0.0)])

    def cost(x: float, y: float) -> int:
        return int(costmap.cost_at(x, y))

    # Entry face at x = 1.5, exit face at x = 2.5; the lane is y 1.0 .. 2.0.
    lane = [(x, y) for y in (1.05, 1.5, 1.95) for x in (1.27, 1.48, 2.52, 2.75, 2.98)]
    assert all(APRON_COST <= cost(x, y) < LETHAL for x, y in lane)  # 0.25 m and 0.5 m long
    # The lane holds the cost up where the gantry's inflation has decayed below it ...
    assert cost(2.98, 1.5) == APRON_COST and cost(3.02, 1.5) < APRON_COST
    # ... and keeps the gantry's higher inflation near its faces, where the band is lethal
    # beside the lane and the highest passable cost in it.
    assert cost(2.52, 1.5) == MAX_NON_LETHAL and cost(2.52, 2.02) == LETHAL
    assert cost(1.12, 1.5) < APRON_COST  # beyond the entry's apron
    assert cost(1.5, 1.5) == LETHAL  # the entry pose lies on the footprint's edge
    assert cost(2.5 + 0.01, 1.5) < LETHAL  # the exit pose, just outside it
    # Beside the gantry a carrier would touch its side: lethal, as within a wall's radius.
    assert cost(2.0, 2.18) == LETHAL and cost(2.0, 0.82) == LETHAL  # centres 0.175 m off
    assert cost(2.0, 2.3) < LETHAL


def test_wall_cost_wins_inside_an_apron() -> None:
    data = np.zeros((60, 80), dtype=np.int8)
    data[:, 24] = OCCUPIED  # a wall at x 1.20 .. 1.25, just before the entry apron
    costmap = build_costmap(OccupancyMap(data, RES), [workstation_geometry(2.0, 1.5, 0.0)])
    assert costmap.cost_at(1.27, 1.5) == LETHAL  # 0.02 m from the wall's face


def test_lab_costmap_keeps_every_pose_a_carrier_plans_to_or_from() -> None:
    scenario = load_scenario("lab")
    geometries = [w.geometry() for w in scenario.workstations]
    costmap = build_costmap(scenario.floor_map(), geometries)
    open_ = costmap.cost < LETHAL
    _, count = ndimage.label(open_, structure=np.ones((3, 3), dtype=bool))
    assert count == 1  # one floor: every open cell reaches every other

    poses = [scenario.start] + [q for g in geometries for q in (g.exit, *g.queue_points)]
    for pose in poses:
        assert costmap.cost_at(pose.x, pose.y) < LETHAL, pose
    for g in geometries:  # the entry cell is lethal but its apron neighbour is open
        assert costmap.cost_at(g.entry.x, g.entry.y) == LETHAL
        assert APRON_COST <= costmap.cost_at(g.entry.x - RES, g.entry.y) < LETHAL


def test_costmap_is_immutable_uint8_and_maps_world_to_cells() -> None:
    costmap = build_costmap(open_floor())
    assert costmap.cost.dtype == np.uint8 and not costmap.cost.flags.writeable
    with pytest.raises(ValueError):
        costmap.cost[0, 0] = 0
    ix, iy = costmap.world_to_cell(1.0, 0.5)
    assert (int(ix), int(iy)) == (20, 10)
    assert costmap.cost_at(-1.0, 0.5) == LETHAL  # off the map
    assert costmap.lethal.sum() == (costmap.cost == LETHAL).sum()


@pytest.mark.parametrize(
    ("kwargs", "words"),
    [
        ({"robot_radius": -0.1}, "robot_radius"),
        ({"inflation_radius": 0.1}, "inflation_radius"),
        ({"cost_scaling": 0.0}, "cost_scaling"),
        ({"apron_cost": 254}, "apron_cost"),
    ],
)
def test_bad_parameters_are_named(kwargs: dict[str, float], words: str) -> None:
    with pytest.raises(ValueError, match=words):
        build_costmap(open_floor(), (), **kwargs)  # type: ignore[arg-type]


def test_costs_out_of_range_are_refused() -> None:
    with pytest.raises(ValueError, match=r"0\.\.254"):
        Costmap(np.full((2, 2), 300), RES)
