"""Walled-off moves and searching on a stricter grid than the token's (workstation lanes)."""

from __future__ import annotations

import numpy as np
import pytest

from spice.traffic import TrafficError, conflicts
from spice.traffic.stap import Grid, Token, plan


def test_closed_edges_are_not_taken() -> None:
    open_grid = Grid(np.zeros((3, 3), dtype=bool))
    walled = Grid(np.zeros((3, 3), dtype=bool), closed=[((1, 0), (1, 1)), ((1, 1), (1, 2))])
    assert walled.distance((1, 0), (1, 1)) == 3  # around through row 0 or 2
    assert open_grid.distance((1, 0), (1, 1)) == 1
    token = Token(walled)
    token.join("a", (1, 0))
    p = plan(token, "a", (1, 0), (1, 2), 0)
    assert p is not None
    steps = list(zip(p.cells, p.cells[1:], strict=False))
    assert ((1, 0), (1, 1)) not in steps and ((1, 1), (1, 2)) not in steps


def test_a_stricter_search_grid_keeps_others_out_of_a_lane() -> None:
    # Row 1, col 1..2 is a lane: open in the token's grid, closed to ordinary plans.
    everyone = np.zeros((3, 4), dtype=bool)
    ordinary = everyone.copy()
    ordinary[1, 1:3] = True
    token = Token(Grid(everyone))
    base = Grid(ordinary)
    token.join("a", (1, 0))
    p = plan(token, "a", (1, 0), (1, 3), 0, grid=base)
    assert p is not None and not {(1, 1), (1, 2)} & set(p.cells)
    token.commit(p)
    token.join("b", (0, 0))
    q = plan(token, "b", (0, 0), (1, 1), 0)  # b is called in: the open grid
    assert q is not None and q.goal == (1, 1)
    token.commit(q)
    assert conflicts([p, q]) == []


def test_a_search_grid_of_another_shape_is_refused() -> None:
    token = Token(Grid(np.zeros((3, 3), dtype=bool)))
    token.join("a", (0, 0))
    with pytest.raises(TrafficError, match="one shape"):
        plan(token, "a", (0, 0), (2, 2), 0, grid=Grid(np.zeros((4, 4), dtype=bool)))
