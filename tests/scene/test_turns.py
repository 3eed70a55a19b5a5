"""A plan is drawn through its turns only: the same polyline in fewer points."""

from __future__ import annotations

import itertools
import math

from hypothesis import given
from hypothesis import strategies as st

from spice.scene.messages import turns

_STEPS = [(1, 0), (1, 1), (0, 1), (-1, 1), (-1, 0), (-1, -1), (0, -1), (1, -1)]


def _on_segment(p: tuple[float, float], a: tuple[float, float], b: tuple[float, float]) -> bool:
    (px, py), (ax, ay), (bx, by) = p, a, b
    length = math.hypot(bx - ax, by - ay)
    cross = abs((bx - ax) * (py - ay) - (by - ay) * (px - ax))
    along = (px - ax) * (bx - ax) + (py - ay) * (by - ay)
    return cross <= 1e-6 * max(length, 1e-9) and -1e-9 <= along <= length**2 + 1e-9


@given(
    st.tuples(st.floats(-20, 20), st.floats(-20, 20)),
    st.lists(st.tuples(st.sampled_from(range(8)), st.integers(1, 6)), max_size=12),
)
def test_every_point_left_out_lies_on_the_way_between_the_kept_ones(
    start: tuple[float, float], runs: list[tuple[int, int]]
) -> None:
    # A grid planner's path: runs of steps in eight directions on a 0.05 m grid, with
    # the float error of adding offsets, turning back included.
    points = [start]
    for direction, count in runs:
        dx, dy = _STEPS[direction]
        for _ in range(count):
            x, y = points[-1]
            points.append((x + 0.05 * dx, y + 0.05 * dy))
    kept = turns(points)
    assert kept[0] is points[0] and kept[-1] is points[-1]
    # Kept points are the path's own, in order; the points between two lie on their segment.
    at = [next(i for i in range(len(points)) if points[i] is p) for p in kept]
    assert at == sorted(at) and len(set(at)) == len(at)
    for i, j in itertools.pairwise(at):
        assert all(_on_segment(p, points[i], points[j]) for p in points[i : j + 1])
    # and nothing kept inside lies on the straight way on between its neighbours
    for a, b, c in zip(kept, kept[1:], kept[2:], strict=False):
        ux, uy, vx, vy = b[0] - a[0], b[1] - a[1], c[0] - b[0], c[1] - b[1]
        assert abs(ux * vy - uy * vx) > 1e-9 or ux * vx + uy * vy <= 0.0


def test_a_path_that_turns_back_keeps_where_it_turned() -> None:
    points = [(0.0, 0.0), (1.0, 0.0), (2.0, 0.0), (1.0, 0.0), (0.5, 0.0)]
    assert turns(points) == [(0.0, 0.0), (2.0, 0.0), (0.5, 0.0)]


def test_a_straight_path_is_its_ends() -> None:
    points = [(0.1 * i, 0.2 * i) for i in range(50)]
    assert turns(points) == [points[0], points[-1]]
    assert turns(points[:2]) == points[:2] and turns([]) == []
