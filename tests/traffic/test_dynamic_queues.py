"""Dynamic queue points (report 3.5, 4.5.2): potentials, params, fields and their steps."""

from __future__ import annotations

import itertools
import math
from dataclasses import replace
from functools import cache
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from spice.errors import ConfigError
from spice.floor import (
    OccupancyMap,
    Pose2D,
    footprint_clearance,
    free_space_polygon,
    inflate,
    point_in_polygon,
    workstation_geometry,
)
from spice.scenario import load_scenario
from spice.traffic.queues.dynamic import QueueField, QueueFloor, queue_fields, scenario_queue_floor
from spice.traffic.queues.params import QueueFieldParams
from spice.traffic.queues.potentials import CONTACT, attractive, footprint_distances, repulsive
from spice.traffic.queues.traffic import Traffic

LAB_YAML = Path(__file__).resolve().parents[2] / "spice" / "data" / "maps" / "a4_lab.yaml"
RATE = 3.0  # Hz, report 4.5.2


@cache
def lab() -> QueueFloor:
    """The lab's queue floor with the default parameters."""
    return scenario_queue_floor(load_scenario("lab"))


@cache
def settled() -> dict[str, tuple[Pose2D, ...]]:
    """The lab's points after 60 s without traffic."""
    return run(lab(), lab().initial_points(), 180)


def run(
    floor: QueueFloor,
    points: dict[str, tuple[Pose2D, ...]],
    steps: int,
    carriers: dict[str, tuple[float, float]] | None = None,
    paths: dict[str, np.ndarray] | None = None,
    headed: dict[str, str] | None = None,
) -> dict[str, tuple[Pose2D, ...]]:
    """`steps` updates at 3 Hz with the same traffic throughout."""
    for _ in range(steps):
        points = floor.step(points, 1 / RATE, carriers or {}, paths, headed)
    return points


def distance_to(path: np.ndarray, x: float, y: float) -> float:
    """Distance from (x, y) to the polyline `path`, one segment at a time (an oracle)."""
    best = math.inf
    for (ax, ay), (bx, by) in itertools.pairwise(path):
        ux, uy = bx - ax, by - ay
        length2 = ux * ux + uy * uy
        t = 0.0 if length2 == 0 else min(1.0, max(0.0, ((x - ax) * ux + (y - ay) * uy) / length2))
        best = min(best, math.hypot(x - ax - t * ux, y - ay - t * uy))
    return best if len(path) > 1 else math.hypot(x - path[0][0], y - path[0][1])


def staircase(waypoints: np.ndarray) -> np.ndarray:
    """The 8-connected cells through integer `waypoints`, each leg a rounded line."""
    cells = [waypoints[:1]]
    for a, b in itertools.pairwise(waypoints):
        n = max(1, int(np.abs(b - a).max()))
        cells.append(np.rint(a + np.arange(1, n + 1)[:, None] / n * (b - a)))
    return np.concatenate(cells).astype(np.float64)


# --- the potentials (Choset ch. 4, report 3.5) ---


def test_attraction_is_quadratic_within_d_star_conic_beyond_and_continuous() -> None:
    zeta, d_star = 0.05, 1.0
    d = np.array([0.0, 0.5, 1.0, 2.0, 3.0])
    assert attractive(d, zeta, d_star) == pytest.approx([0.0, 0.00625, 0.025, 0.075, 0.125])
    below, above = attractive([d_star - 1e-9, d_star + 1e-9], zeta, d_star)
    assert below == pytest.approx(above, abs=1e-9)
    slopes = (
        np.diff(
            attractive([d_star - 2e-6, d_star - 1e-6, d_star + 1e-6, d_star + 2e-6], zeta, d_star)
        )
        / 1e-6
    )
    assert slopes[0] == pytest.approx(slopes[2], rel=1e-3)  # C1 at d*: both slopes zeta d*
    grid = np.linspace(0, 5, 501)
    assert np.all(np.diff(attractive(grid, zeta, d_star)) > 0)


def test_repulsion_is_zero_beyond_q_star_and_rises_as_the_clearance_falls() -> None:
    eta, q_star = 0.1, 0.3
    assert np.all(repulsive([q_star + 1e-9, 0.5, 3.0], eta, q_star) == 0.0)
    assert repulsive(q_star, eta, q_star) == pytest.approx(0.0)
    assert repulsive(0.1, eta, q_star) == pytest.approx(0.5 * eta * (1 / 0.1 - 1 / q_star) ** 2)
    # Falling clearance, through contact and into overlap: strictly rising and finite.
    gaps = np.linspace(q_star, -0.5, 2001)
    values = repulsive(gaps, eta, q_star)
    assert np.all(np.diff(values) > 0) and np.all(np.isfinite(values))
    below, above = repulsive([CONTACT - 1e-12, CONTACT + 1e-12], eta, q_star)
    assert below == pytest.approx(above)


@settings(max_examples=80, deadline=None)
@given(
    cells=st.lists(st.tuples(st.floats(0, 4), st.floats(0, 4)), min_size=1, max_size=8),
    carriers=st.lists(st.tuples(st.floats(0, 4), st.floats(0, 4)), max_size=3),
    paths=st.lists(
        st.lists(st.tuples(st.integers(0, 80), st.integers(0, 80)), min_size=1, max_size=8),
        max_size=4,
    ),
    groups=st.lists(st.integers(-1, 1), min_size=7, max_size=7),
)
def test_traffic_repulsion_matches_a_brute_force_sum(
    cells: list[tuple[float, float]],
    carriers: list[tuple[float, float]],
    paths: list[list[tuple[int, int]]],
    groups: list[int],
) -> None:
    """Pair filtering, straight-run dropping and group exclusion change nothing."""
    p = QueueFieldParams()
    # Grid-planner-like paths: a pose on every 0.05 m cell centre between the waypoints,
    # so with straight runs (whose inner poses Traffic drops) and staircases.
    lines = [0.025 + 0.05 * staircase(np.array(path)) for path in paths]
    carrier_group, path_group = groups[: len(carriers)], groups[3 : 3 + len(lines)]
    xy = np.array(cells)
    group = np.zeros(len(xy), dtype=np.int64)
    group[len(xy) // 2 :] = 1  # two workstations' points: the first half, the second
    got = Traffic.of(carriers, lines, carrier_group, path_group).repulsion(
        xy, np.arange(len(xy)), p, xy, group, 0.0
    )
    body = 2 * p.carrier_radius
    for m, (x, y) in enumerate(cells):
        want = sum(
            float(repulsive(math.hypot(x - cx, y - cy) - body, 0.1, p.carrier_influence))
            for (cx, cy), g in zip(carriers, carrier_group, strict=True)
            if g != group[m]
        )
        want += sum(
            float(repulsive(distance_to(line, x, y) - body, 0.1, p.path_influence))
            for line, g in zip(lines, path_group, strict=True)
            if g != group[m]
        )
        assert got[m] == pytest.approx(want, rel=1e-9, abs=1e-12)


# --- parameters ---


def test_defaults_are_the_original_gains() -> None:
    p = QueueFieldParams()
    assert (p.workstation_repulsion, p.carrier_repulsion, p.wall_repulsion) == (0.05, 0.1, 0.1)
    assert (p.path_repulsion, p.queue_repulsion, p.entry_attraction) == (0.1, 0.1, 0.05)
    assert p.max_speed == 0.33
    assert QueueFieldParams.from_params({}) == p
    assert QueueFieldParams.from_params({"other_strategy": {"x": 1}}) == p


def test_from_params_reads_the_dynamic_queues_table() -> None:
    p = QueueFieldParams.from_params({"dynamic_queues": {"max_speed": 0.5, "path_influence": 1}})
    assert p.max_speed == 0.5 and p.path_influence == 1.0
    assert isinstance(p.path_influence, float)


def test_a_scenario_file_sets_the_params(tmp_path: Path) -> None:
    text = (Path(load_scenario("lab").source)).read_text(encoding="utf-8")
    text = text.replace('floor = "../maps/a4_lab.yaml"', f'floor = "{LAB_YAML.as_posix()}"')
    text += "\n[params.dynamic_queues]\nwall_repulsion = 0.2\nmax_speed = 0.5\n"
    (tmp_path / "lab.toml").write_text(text, encoding="utf-8")
    floor = scenario_queue_floor(load_scenario(tmp_path / "lab.toml"))
    params = next(iter(floor.fields.values())).params
    assert (params.wall_repulsion, params.max_speed) == (0.2, 0.5)


@pytest.mark.parametrize(
    ("table", "message"),
    [
        ({"wal_repulsion": 0.1}, "params.dynamic_queues.wal_repulsion: is not a known key"),
        ({"max_speed": "fast"}, "params.dynamic_queues.max_speed: 'fast' is not a number."),
        ({"wall_repulsion": True}, "params.dynamic_queues.wall_repulsion: True is not a number."),
        ({"path_repulsion": math.nan}, "path_repulsion: nan is not a finite number."),
        ({"queue_repulsion": -0.1}, "queue_repulsion: -0.1 is negative"),
        ({"max_speed": 0}, "params.dynamic_queues.max_speed: 0 must be more than 0."),
        ({"wall_influence": 0.0}, "wall_influence: 0.0 must be more than 0."),
    ],
)
def test_from_params_names_the_bad_key(table: dict[str, object], message: str) -> None:
    with pytest.raises(ConfigError, match=message.replace(".", r"\.").replace("(", r"\(")) as err:
        QueueFieldParams.from_params({"dynamic_queues": table})
    assert "\n" not in str(err.value)


def test_from_params_wants_a_table() -> None:
    with pytest.raises(ConfigError, match=r"params\.dynamic_queues: 3 is not a table\."):
        QueueFieldParams.from_params({"dynamic_queues": 3})


def test_a_gain_of_zero_switches_a_repulsor_off() -> None:
    assert QueueFieldParams(carrier_repulsion=0.0).carrier_repulsion == 0.0


# --- the static field ---


def test_valid_cells_are_on_the_floor_clear_of_walls_and_footprints() -> None:
    scenario = load_scenario("lab")
    omap = scenario.floor_map()
    field = next(iter(lab().fields.values()))
    assert field.shape == omap.shape
    iy, ix = np.nonzero(np.isfinite(field.static))
    x, y = field.cell_to_world(ix, iy)
    assert point_in_polygon(x, y, free_space_polygon(omap)).all()
    assert not inflate(omap)[iy, ix].any()  # a queued carrier touches no wall
    for station in scenario.workstations:
        clearance = footprint_distances(x, y, station.geometry())
        assert clearance.min() > field.params.carrier_radius
        k = int(np.argmin(clearance))  # the vectorised form agrees with the floor's own
        assert footprint_clearance(station.geometry(), x[k], y[k]) == pytest.approx(clearance[k])


def test_fields_differ_only_by_the_attraction_to_their_own_entry() -> None:
    fields = list(lab().fields.values())
    valid = np.isfinite(fields[0].static)
    iy, ix = np.nonzero(valid)
    x, y = fields[0].cell_to_world(ix, iy)
    shared = []
    for field in fields:
        assert np.array_equal(np.isfinite(field.static), valid)
        pull = attractive(np.hypot(x - field.entry.x, y - field.entry.y), 0.05, 1.0)
        shared.append(field.static[iy, ix] - pull)  # walls and workstations: the same for all
    for rest in shared[1:]:
        assert np.allclose(rest, shared[0], rtol=0, atol=1e-9)


def test_a_coarser_field_and_a_too_fine_one() -> None:
    omap = load_scenario("lab").floor_map()
    stations = [s.geometry() for s in load_scenario("lab").workstations]
    (coarse, *_) = queue_fields(omap, stations, QueueFieldParams(resolution=0.1))
    assert coarse.shape == (round(omap.height / 2), round(omap.width / 2))
    assert np.isfinite(coarse.static).any()
    with pytest.raises(ConfigError, match=r"resolution: 0\.01 m is finer than the map's 0\.05 m"):
        queue_fields(omap, stations, QueueFieldParams(resolution=0.01))


def test_initial_points_are_the_static_ones_snapped_to_valid_cells() -> None:
    for field in lab().fields.values():
        for home, point in zip(field.home, field.initial_points(), strict=True):
            assert math.hypot(point.x - home.x, point.y - home.y) <= field.resolution
            assert field.is_valid(point.x, point.y)


def test_settled_points_keep_well_clear_of_the_workstations() -> None:
    # Report 5.3: dynamic points too close to the lethal footprints got carriers stuck.
    # The static points keep 0.25 m; the settled dynamic ones keep more than 0.6 m.
    stations = [s.geometry() for s in load_scenario("lab").workstations]
    for points in settled().values():
        for p in points:
            assert min(footprint_clearance(g, p.x, p.y) for g in stations) > 0.6


# --- steps: invariants under random traffic ---

COORD_X = st.floats(0.0, 9.5)
COORD_Y = st.floats(0.0, 6.4)
XY = st.tuples(COORD_X, COORD_Y)
PATH = st.lists(XY, min_size=1, max_size=6).map(np.array)


@settings(max_examples=60, deadline=None)
@given(
    name=st.sampled_from(["back_cover_cell", "drill_cell", "fuses_cell", "lid_cell"]),
    carriers=st.lists(XY, max_size=5),
    paths=st.lists(PATH, max_size=5),
    dt=st.floats(0.0, 2.0),
    steps=st.integers(1, 4),
)
def test_a_step_keeps_points_valid_slow_apart_and_facing_the_entry(
    name: str, carriers: list[tuple[float, float]], paths: list[np.ndarray], dt: float, steps: int
) -> None:
    field = lab().fields[name]
    points = settled()[name]
    for path in paths:
        path.flags.writeable = False  # inputs are read, never written
    for _ in range(steps):
        before = points
        points = field.step(points, dt, carriers, paths)
        assert points == field.step(before, dt, carriers, paths)  # pure and deterministic
        for old, new in zip(before, points, strict=True):
            assert field.is_valid(new.x, new.y)
            assert math.hypot(new.x - old.x, new.y - old.y) <= field.params.max_speed * dt + 1e-9
            facing = math.atan2(field.entry.y - new.y, field.entry.x - new.x)
            assert new.theta == pytest.approx(facing)
        for i, a in enumerate(points):
            for j in range(i + 1, len(points)):
                b, was = points[j], math.hypot(before[i].x - before[j].x, before[i].y - before[j].y)
                gap = math.hypot(a.x - b.x, a.y - b.y)
                assert gap >= min(field.params.min_gap, was) - 1e-9


def test_the_three_points_of_a_workstation_stay_apart_under_traffic() -> None:
    rng = np.random.default_rng(2023)
    floor, points = lab(), dict(settled())
    for _ in range(300):  # 100 s of carriers and paths jumping about
        ids = [f"c{k}" for k in range(5)]
        carriers = {c: (rng.uniform(0.5, 9), rng.uniform(0.5, 6)) for c in ids}
        paths = {c: rng.uniform([0.5, 0.5], [9, 6], size=(3, 2)) for c in ids}
        points = floor.step(points, 1 / RATE, carriers, paths)
        for name, pts in points.items():
            gaps = [
                math.hypot(a.x - b.x, a.y - b.y) for i, a in enumerate(pts) for b in pts[i + 1 :]
            ]
            assert min(gaps) >= floor.fields[name].params.min_gap, name


def test_dt_below_one_cell_of_travel_moves_nothing_and_a_negative_dt_is_refused() -> None:
    field = lab().fields["lid_cell"]
    points = field.initial_points()
    assert field.step(points, 0.0) == points
    assert field.step(points, 0.9 * field.resolution / field.params.max_speed) == points
    with pytest.raises(ValueError, match="dt must be a non-negative number"):
        field.step(points, -1.0)


def test_a_long_dt_searches_the_whole_floor_in_bounded_memory() -> None:
    # A minute of travel reaches every cell: thousands of candidates per point, which
    # must not turn into a candidates-by-candidates matrix.
    field = lab().fields["lid_cell"]
    points = field.step(field.initial_points(), 60.0)
    assert all(field.is_valid(p.x, p.y) for p in points)
    gaps = [math.hypot(a.x - b.x, a.y - b.y) for i, a in enumerate(points) for b in points[i + 1 :]]
    assert min(gaps) >= field.params.min_gap


def test_a_point_off_the_cell_centres_stays_until_it_reaches_one() -> None:
    field = lab().fields["lid_cell"]
    start = field.initial_points()[0]
    odd = Pose2D(start.x + 0.02, start.y + 0.01, 0.0)
    (moved,) = field.step((odd,), 0.01)
    assert (moved.x, moved.y) == (odd.x, odd.y)
    assert moved.theta == pytest.approx(math.atan2(field.entry.y - odd.y, field.entry.x - odd.x))


# --- the acceptance case of issue 4: out of a planned path and back ---


@pytest.mark.parametrize("name", ["back_cover_cell", "drill_cell", "fuses_cell", "lid_cell"])
def test_a_point_moves_out_of_a_planned_path_over_it_and_back_when_it_is_gone(name: str) -> None:
    floor, before = lab(), settled()
    head = before[name][0]
    field = floor.fields[name]
    # A path straight through the head of the queue, across the line to the entry.
    radial = np.array([head.x - field.entry.x, head.y - field.entry.y])
    across = np.array([-radial[1], radial[0]]) / np.linalg.norm(radial)
    path = np.array([(head.x, head.y)]) + np.outer([-2.0, 2.0], across)
    pushed = run(floor, before, 9, paths={"polybot01": path})  # 3 s
    out = pushed[name][0]
    # A carrier on the path passes the queued one: centres more than two radii apart.
    assert distance_to(path, out.x, out.y) > 2 * field.params.carrier_radius + 0.05
    back = run(floor, pushed, 60)  # 20 s without the path
    assert (back[name][0].x, back[name][0].y) == (head.x, head.y)


def test_a_carrier_headed_to_the_workstation_does_not_push_its_points() -> None:
    floor, before = lab(), settled()
    head = before["lid_cell"][0]
    here = {"polybot01": (head.x, head.y)}
    headed = run(floor, before, 6, carriers=here, headed={"polybot01": "lid_cell"})
    assert headed["lid_cell"][0] == head
    passing = run(floor, before, 6, carriers=here)
    assert math.hypot(passing["lid_cell"][0].x - head.x, passing["lid_cell"][0].y - head.y) > 0.3


# --- the floor steps all workstations as the fields would one by one ---


def test_the_floor_steps_like_each_field_in_turn() -> None:
    rng = np.random.default_rng(7)
    floor = lab()
    together, apart = dict(settled()), dict(settled())
    for _ in range(60):
        ids = [f"polybot{k}" for k in range(1, 6)]
        carriers = {c: (rng.uniform(0.5, 9), rng.uniform(0.5, 6)) for c in ids}
        paths = {c: rng.uniform([0.5, 0.5], [9, 6], size=(4, 2)) for c in ids}
        headed = {"polybot1": "lid_cell", "polybot2": "drill_cell"}
        together = floor.step(together, 1 / RATE, carriers, paths, headed)
        for name, field in floor.fields.items():
            mine = [c for c in ids if headed.get(c) != name]
            others = [(p.x, p.y) for o, pts in apart.items() if o != name for p in pts]
            apart[name] = field.step(
                apart[name],
                1 / RATE,
                [carriers[c] for c in mine],
                [paths[c] for c in mine],
                others=others,
            )
        assert together == apart


def test_fields_of_one_floor_must_share_grid_and_params() -> None:
    fields = dict(lab().fields)
    odd = replace(fields["lid_cell"], params=QueueFieldParams(max_speed=0.5))
    with pytest.raises(ValueError, match="lid_cell is not on the same grid and params"):
        QueueFloor({**fields, "lid_cell": odd})


def test_a_lone_workstation_in_an_empty_room() -> None:
    data = np.zeros((120, 160), dtype=np.int8)
    data[0, :] = data[-1, :] = data[:, 0] = data[:, -1] = 100
    (field,) = queue_fields(OccupancyMap(data, 0.05), [workstation_geometry(4.0, 3.0, 0.0)])
    assert isinstance(field, QueueField)
    points = field.initial_points()
    for _ in range(150):
        points = field.step(points, 1 / RATE)
    # Attracted to the entry (3.5, 3.0), kept a carrier's width and more off it.
    for p in points:
        assert 0.8 < math.hypot(p.x - 3.5, p.y - 3.0) < 1.6
