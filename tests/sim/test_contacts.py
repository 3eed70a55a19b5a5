"""Contacts vs brute-force oracles, and the response: stuck head-on, free to back off."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from spice.floor import load_map, point_in_polygon
from spice.floor.discs import disc_hits_grid, disc_hits_polygon
from spice.sim import (
    BodyState,
    Resolution,
    StaticWorld,
    can_escape,
    carrier_pairs_in_contact,
    relative_speed,
    resolve,
    step,
    track,
)

R = 0.22
MAPS = Path(__file__).resolve().parents[2] / "fixtures" / "maps"


def brute_pairs(xs: list[float], ys: list[float], radius: float) -> list[tuple[int, int]]:
    n = len(xs)
    return [
        (i, j)
        for i in range(n)
        for j in range(i + 1, n)
        if (xs[i] - xs[j]) ** 2 + (ys[i] - ys[j]) ** 2 < (2 * radius) ** 2
    ]


@given(
    st.lists(st.tuples(st.floats(-3, 3), st.floats(-3, 3)), max_size=30),
    st.floats(0.01, 1.0),
)
def test_pairs_match_brute_force(points: list[tuple[float, float]], radius: float) -> None:
    xs, ys = [p[0] for p in points], [p[1] for p in points]
    assert carrier_pairs_in_contact(xs, ys, radius) == brute_pairs(xs, ys, radius)


def test_pairs_are_sorted_and_touching_is_not_contact() -> None:
    xs, ys = [0.0, 5.0, 0.3, 0.44, 5.1], [0.0, 5.0, 0.0, 0.0, 5.0]
    assert carrier_pairs_in_contact(xs, ys, R) == [(0, 2), (1, 4), (2, 3)]
    assert carrier_pairs_in_contact([0.0, 0.44], [0.0, 0.0], R) == []  # exactly 2 R apart
    assert carrier_pairs_in_contact([], [], R) == []
    with pytest.raises(ValueError, match="one length"):
        carrier_pairs_in_contact([0.0, 1.0], [0.0], R)


def boundary_distance(x: float, y: float, polygon: np.ndarray) -> float:
    """Distance from (x, y) to the nearest edge of `polygon` (world corners), with numpy."""
    a, b = polygon, np.roll(polygon, -1, axis=0)
    ab, ap = b - a, np.array([x, y]) - a
    t = np.clip(np.sum(ap * ab, axis=1) / np.sum(ab * ab, axis=1), 0.0, 1.0)
    return float(np.min(np.hypot(*(ap - t[:, None] * ab).T)))


def square_distance_oracle(x: float, y: float, square: np.ndarray) -> float:
    """0 inside `square`, else the distance to its nearest edge."""
    return 0.0 if point_in_polygon(x, y, square) else boundary_distance(x, y, square)


def grid_oracle(
    x: float,
    y: float,
    radius: float,
    blocked: np.ndarray,
    res: float,
    origin: tuple[float, ...],
    outside_blocked: bool = True,
) -> bool:
    """Every blocked cell as a world-frame square; plus, if so asked, the outside of the grid."""
    ox, oy, yaw = (*origin, 0.0)[:3]
    c, s = math.cos(yaw), math.sin(yaw)

    def world(u: float, v: float) -> tuple[float, float]:
        return ox + res * (c * u - s * v), oy + res * (s * u + c * v)

    h, w = blocked.shape
    outline = np.array([world(0, 0), world(w, 0), world(w, h), world(0, h)])
    off_grid = not point_in_polygon(x, y, outline) or boundary_distance(x, y, outline) < radius
    if off_grid and outside_blocked:
        return True
    for iy, ix in zip(*np.nonzero(blocked), strict=True):
        cell = np.array(
            [world(ix, iy), world(ix + 1, iy), world(ix + 1, iy + 1), world(ix, iy + 1)]
        )
        if square_distance_oracle(x, y, cell) < radius:
            return True
    return False


@settings(max_examples=300, deadline=None)
@given(
    cells=st.lists(st.booleans(), min_size=48, max_size=48),
    x=st.floats(-0.4, 0.8),
    y=st.floats(-0.4, 0.7),
    radius=st.floats(0.01, 0.3),
    yaw=st.sampled_from([0.0, 0.0, 0.3, -1.2, -2.0]),
    outside_blocked=st.booleans(),
)
def test_disc_hits_grid_matches_brute_force(
    cells: list[bool], x: float, y: float, radius: float, yaw: float, outside_blocked: bool
) -> None:
    blocked = np.array(cells, dtype=bool).reshape(6, 8)
    blocked[np.arange(6) % 2 == 0, :] &= np.array(cells[:8])  # sparser rows, more misses
    origin = (0.01, -0.02, yaw)
    found = disc_hits_grid(x, y, radius, blocked, 0.05, origin, outside_blocked)
    if found != grid_oracle(x, y, radius, blocked, 0.05, origin, outside_blocked):
        # Only a disc within 1e-9 m of tangent may differ: rounding decides either way there.
        smaller = grid_oracle(x, y, radius - 1e-9, blocked, 0.05, origin, outside_blocked)
        assert smaller != grid_oracle(x, y, radius + 1e-9, blocked, 0.05, origin, outside_blocked)


def test_disc_hits_grid_edges_and_outside() -> None:
    blocked = np.zeros((20, 20), dtype=bool)
    blocked[10, 10] = True  # cell [0.5, 0.55] x [0.5, 0.55]

    def hits(x: float, y: float, outside_blocked: bool = True) -> bool:
        return disc_hits_grid(x, y, R, blocked, 0.05, (0.0, 0.0), outside_blocked)

    assert hits(0.5 - R + 1e-9, 0.52)
    assert not hits(0.5 - R - 1e-9, 0.52)
    assert not hits(0.28, 0.28)  # diagonal to the cell corner: 0.22 * sqrt(2) away from it
    assert hits(0.55 + 0.15, 0.55 + 0.15)
    assert not hits(0.25, 0.25, outside_blocked=False) and not hits(0.25, 0.25)
    assert hits(0.21, 0.5) and not hits(0.21, 0.3, outside_blocked=False)
    assert not hits(-5.0, -5.0, outside_blocked=False)


def test_disc_hanging_off_the_grid_sees_only_the_cells_under_it() -> None:
    # Centre at (-3.9, 5.2) cells, radius 5 cells: the disc reaches the grid (columns 0 and
    # 1) in its middle rows, not in row 0, where its chord ends left of the grid; cell (0, 0)
    # is 5.73 cells away.
    blocked = np.zeros((6, 8), dtype=bool)
    blocked[0, 0] = True
    assert not disc_hits_grid(-0.195, 0.26, 0.25, blocked, 0.05, (0.0, 0.0), False)
    assert disc_hits_grid(-0.195, 0.26, 0.3, blocked, 0.05, (0.0, 0.0), False)
    world = StaticWorld(blocked, 0.05, (0.0, 0.0), 0.25, outside_blocked=False)
    assert not world.hits(-0.195, 0.26)


def test_disc_hits_grid_on_the_lab_map_matches_brute_force() -> None:
    lab = load_map(MAPS / "a4_lab.yaml")
    blocked = lab.data != 0
    rng = np.random.default_rng(3)
    h, w = blocked.shape
    ox, oy, _ = lab.origin
    # Brute force by dilation: a disc hits iff its centre is within R of some blocked cell.
    iy, ix = np.nonzero(blocked)
    for x, y in zip(
        rng.uniform(ox, ox + w * lab.resolution, 300),
        rng.uniform(oy, oy + h * lab.resolution, 300),
        strict=True,
    ):
        u, v = (x - ox) / lab.resolution, (y - oy) / lab.resolution
        cx, cy = np.clip(u, ix, ix + 1) - u, np.clip(v, iy, iy + 1) - v
        r = R / lab.resolution
        near_wall = bool(np.any(cx * cx + cy * cy < r * r))
        off_map = u < r or v < r or u + r > w or v + r > h
        assert disc_hits_grid(x, y, R, blocked, lab.resolution, lab.origin) == (
            near_wall or off_map
        )


def rectangle(cx: float, cy: float, length: float, width: float, yaw: float) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    half = [(length / 2, width / 2), (-length / 2, width / 2), (-length / 2, -width / 2)]
    half.append((length / 2, -width / 2))
    return np.array([(cx + c * a - s * b, cy + s * a + c * b) for a, b in half])


@given(
    x=st.floats(-2, 2),
    y=st.floats(-2, 2),
    radius=st.floats(0.01, 0.5),
    length=st.floats(0.1, 2.0),
    width=st.floats(0.1, 2.0),
    yaw=st.floats(-math.pi, math.pi),
)
def test_disc_hits_polygon_matches_brute_force(
    x: float, y: float, radius: float, length: float, width: float, yaw: float
) -> None:
    corners = rectangle(0.3, -0.2, length, width, yaw)
    expected = square_distance_oracle(x, y, corners) < radius
    assert disc_hits_polygon(x, y, radius, corners) == expected
    assert disc_hits_polygon(x, y, radius, corners[::-1].tolist()) == expected


def test_disc_hits_polygon_workstation() -> None:
    station = rectangle(2.0, 1.0, 1.0, 1.0, 0.0)  # the report's 1 m square (section 4.5.1)
    assert disc_hits_polygon(2.0, 1.0, R, station)  # centre inside
    assert disc_hits_polygon(2.0, 1.5 + R - 1e-9, R, station)
    assert not disc_hits_polygon(2.0, 1.5 + R + 1e-9, R, station)
    assert not disc_hits_polygon(2.5 + 0.16, 1.5 + 0.16, R, station)  # off the corner


# --- response ---------------------------------------------------------------------------


def tick(
    states: list[BodyState], commands: list[tuple[float, float]]
) -> list[tuple[BodyState, Resolution]]:
    """One simulator tick, resolved against the others' positions at the start of the tick."""
    before = [(s.x, s.y) for s in states]
    out = []
    for k, (s, (v, omega)) in enumerate(zip(states, commands, strict=True)):
        others = before[:k] + before[k + 1 :]
        proposed = step(s, v, omega, 0.1)
        out.append((proposed, resolve(s, proposed, others, R)))
    return out


def test_head_on_robots_get_stuck_for_good() -> None:
    a, b = BodyState(0.0, 0.0, 0.0, 0.3), BodyState(0.6, 0.0, math.pi, 0.3)
    for _ in range(100):  # each drives to a goal behind the other with the STAP controller
        cmds = [track(a.x, a.y, a.theta, 2.0, 0.0, None), track(b.x, b.y, b.theta, -1.4, 0.0, None)]
        (pa, ra), (pb, rb) = tick([a, b], cmds)
        a, b = ra.state, rb.state
    assert ra.blocked and rb.blocked and ra.by == rb.by == (0,)
    assert math.hypot(a.x - b.x, a.y - b.y) == pytest.approx(2 * R, abs=0.03)
    assert a.v == b.v == 0.0
    assert not can_escape(pa, (b.x, b.y), R) and not can_escape(pb, (a.x, a.y), R)  # fatal


def test_a_robot_reversing_away_may_move_even_while_overlapping() -> None:
    a, b = BodyState(0.0, 0.0, 0.0, 0.0), BodyState(0.40, 0.0, math.pi)  # overlapping by 4 cm
    proposed = step(a, -0.3, 0.0, 0.1)
    state, blocked, by, static = resolve(a, proposed, [(b.x, b.y)], R)
    assert not blocked and by == () and not static and state is proposed
    assert can_escape(proposed, (b.x, b.y), R)
    forward = step(a, 0.3, 0.0, 0.1)
    assert resolve(a, forward, [(b.x, b.y)], R).blocked
    assert not can_escape(forward, (b.x, b.y), R)


def test_turning_on_the_spot_and_sliding_away_are_allowed_in_contact() -> None:
    a, other = BodyState(0.0, 0.0, 0.0, 0.0, 0.0), [(0.43, 0.0)]
    turn = step(a, 0.0, 1.0, 0.1)
    assert not resolve(a, turn, other, R).blocked
    sideways = step(BodyState(0.0, 0.0, math.pi / 2, 0.2), 0.2, 0.0, 0.1)  # a scrape: tangential
    assert not resolve(a, sideways, other, R).blocked


def test_a_refused_move_keeps_the_position_and_the_turn() -> None:
    a = BodyState(0.0, 0.0, 0.0, 0.4, 0.5)
    proposed = step(a, 0.4, 0.5, 0.1)
    state, blocked, by, static = resolve(a, proposed, [(5.0, 5.0), (0.45, 0.0)], R)
    assert blocked and by == (1,) and not static
    assert state == BodyState(0.0, 0.0, proposed.theta, 0.0, proposed.omega)
    walled = resolve(a, proposed, [], R, static_hit=True)
    assert walled.blocked and walled.static and walled.by == ()


def test_robots_that_diverge_after_a_scrape_carry_on() -> None:
    # Overlapping slightly after both moved into one gap; each turned away: a small collision.
    a = BodyState(0.0, 0.0, -math.pi / 2 - 0.3, 0.2)
    b = BodyState(0.43, 0.0, math.pi / 2 - 0.3, 0.2)
    (pa, ra), (pb, rb) = tick([a, b], [(0.2, 0.0), (0.2, 0.0)])
    assert not ra.blocked and not rb.blocked
    assert can_escape(pa, (b.x, b.y), R) and can_escape(pb, (a.x, a.y), R)


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_sequential_resolution_never_lets_carriers_overlap(seed: int) -> None:
    rng = np.random.default_rng(seed)
    states = [BodyState(0.5 * i, 0.5 * j, rng.uniform(-3, 3)) for i in range(3) for j in range(3)]
    for _ in range(60):
        for k, s in enumerate(states):
            cmd = rng.uniform(-0.4, 0.4), rng.uniform(-1.56, 1.56)
            others = [(o.x, o.y) for n, o in enumerate(states) if n != k]
            states[k] = resolve(s, step(s, *cmd, 0.1), others, R).state
        xs, ys = [s.x for s in states], [s.y for s in states]
        assert carrier_pairs_in_contact(xs, ys, R) == []


def test_can_escape_definition() -> None:
    me = BodyState(0.0, 0.0, 0.0, 0.2)
    assert can_escape(me, (1.0, 0.0), R)  # not in contact at all
    assert not can_escape(me, (0.4, 0.0), R)  # driving into it
    assert can_escape(me, (-0.4, 0.0), R)  # driving away from it
    assert can_escape(BodyState(0.0, 0.0, 0.0, -0.2), (0.4, 0.0), R)  # reversing away
    assert not can_escape(BodyState(0.0, 0.0, 0.0, 0.0, 1.0), (0.4, 0.0), R)  # only turning
    assert can_escape(me, (0.0, 0.0), R) and not can_escape(BodyState(0, 0, 0), (0.0, 0.0), R)


def test_relative_speed_is_the_closing_speed() -> None:
    a, b = BodyState(0.0, 0.0, 0.0, 0.4), BodyState(1.0, 0.0, math.pi, 0.4)
    assert relative_speed(a, b) == pytest.approx(0.8)
    assert relative_speed(b, a) == pytest.approx(0.8)
    assert relative_speed(a, BodyState(1.0, 0.0, 0.0, 0.4)) == pytest.approx(0.0)  # convoy
    assert relative_speed(a, BodyState(-1.0, 0.0, math.pi, 0.3)) == pytest.approx(-0.7)
    assert relative_speed(a, BodyState(1.0, 0.0, math.pi / 2, 0.3)) == pytest.approx(0.4)
    assert relative_speed(a, BodyState(0.0, 0.0, math.pi / 2, 0.3)) == pytest.approx(0.5)


@settings(max_examples=200, deadline=None)
@given(
    st.lists(
        st.tuples(
            st.floats(-20, 20, allow_nan=False, allow_infinity=False),
            st.floats(-20, 20, allow_nan=False, allow_infinity=False),
        ),
        max_size=60,
    ),
    st.floats(0.05, 5.0),
)
def test_the_grid_finds_exactly_the_neighbours_every_pair_would(
    points: list[tuple[float, float]], reach: float
) -> None:
    from spice.sim.contacts import neighbours

    brute = [
        [
            j
            for j, (ox, oy) in enumerate(points)
            if j != i and (x - ox) ** 2 + (y - oy) ** 2 < reach * reach
        ]
        for i, (x, y) in enumerate(points)
    ]
    assert neighbours(points, reach) == brute
