"""The static grid: neighbours and exact BFS distances."""

from __future__ import annotations

from collections import deque

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from spice.traffic import UNREACHABLE, Grid, TrafficError

from .maps import grid


def reference_distances(blocked: np.ndarray, goal: tuple[int, int]) -> dict[tuple[int, int], int]:
    height, width = blocked.shape
    dist = {goal: 0}
    queue = deque([goal])
    while queue:
        r, c = queue.popleft()
        for nr, nc in ((r - 1, c), (r + 1, c), (r, c - 1), (r, c + 1)):
            ok = 0 <= nr < height and 0 <= nc < width and not blocked[nr, nc]
            if ok and (nr, nc) not in dist:
                dist[(nr, nc)] = dist[(r, c)] + 1
                queue.append((nr, nc))
    return dist


@settings(max_examples=100, deadline=None)
@given(st.integers(1, 14), st.integers(1, 14), st.floats(0, 0.5), st.integers(0, 2**32 - 1))
def test_distances_match_a_plain_bfs(height: int, width: int, density: float, seed: int) -> None:
    rng = np.random.default_rng(seed)
    blocked = rng.random((height, width)) < density
    free = np.argwhere(~blocked)
    if len(free) == 0:
        return
    goal = (int(free[0][0]), int(free[0][1]))
    table = Grid(blocked).distances(goal)
    expected = reference_distances(blocked, goal)
    for r in range(height):
        for c in range(width):
            want = expected.get((r, c), UNREACHABLE)
            assert table[r * width + c] == (want if not blocked[r, c] else UNREACHABLE)


def test_neighbours_are_wait_then_free_4_neighbours() -> None:
    g = Grid(grid(".#.\n..."))
    assert g.neighbours[g.index((1, 1))] == (4, 5, 3)  # wait, E, W; N is a wall
    assert g.neighbours[1] == ()
    assert g.free_count == 5


def test_grid_rejects_bad_arrays_and_cells() -> None:
    with pytest.raises(TrafficError, match="2-D"):
        Grid(np.zeros(3, dtype=bool))
    g = Grid(grid(".#"))
    with pytest.raises(TrafficError, match="blocked"):
        g.index((0, 1))
    with pytest.raises(TrafficError, match="off the grid"):
        g.index((0, 2))
    assert not g.blocked.flags.writeable
