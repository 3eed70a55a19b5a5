"""The static grid: neighbours and exact BFS distances."""

from __future__ import annotations

from collections import deque

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from spice.traffic import TrafficError
from spice.traffic.stap import UNREACHABLE, Grid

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


def _reference_moves(
    blocked: np.ndarray, walls: set[tuple[tuple[int, int], tuple[int, int]]]
) -> list[tuple[int, ...]]:
    """Per cell index: itself, then N, E, S, W if on the grid, free and not walled off."""
    height, width = blocked.shape
    moves: list[tuple[int, ...]] = []
    for r in range(height):
        for c in range(width):
            if blocked[r, c]:
                moves.append(())
                continue
            out = [r * width + c]
            for nr, nc in ((r - 1, c), (r, c + 1), (r + 1, c), (r, c - 1)):
                on = 0 <= nr < height and 0 <= nc < width
                if on and not blocked[nr, nc] and ((r, c), (nr, nc)) not in walls:
                    out.append(nr * width + nc)
            moves.append(tuple(out))
    return moves


@settings(max_examples=100, deadline=None)
@given(
    st.integers(1, 12),
    st.integers(1, 12),
    st.floats(0, 0.6),
    st.floats(0, 0.5),
    st.integers(0, 2**32 - 1),
)
def test_moves_and_adjacency_match_a_plain_definition(
    height: int, width: int, density: float, wall_share: float, seed: int
) -> None:
    rng = np.random.default_rng(seed)
    blocked = rng.random((height, width)) < density
    # Walls between some pairs of neighbouring free cells (closed both ways, as given).
    pairs = [
        ((r, c), (r + dr, c + dc))
        for r in range(height)
        for c in range(width)
        for dr, dc in ((0, 1), (1, 0))
        if r + dr < height and c + dc < width and not blocked[r, c] and not blocked[r + dr, c + dc]
    ]
    closed = [p for p in pairs if rng.random() < wall_share]
    walls = {w for a, b in closed for w in ((a, b), (b, a))}
    g = Grid(blocked, closed)
    expected = _reference_moves(blocked, walls)
    assert g.neighbours == expected
    # The BFS graph has exactly the same moves, waits aside.
    adjacency = g.adjacency.toarray()
    for i, moves in enumerate(expected):
        assert sorted(np.flatnonzero(adjacency[i]).tolist()) == sorted(moves[1:])
