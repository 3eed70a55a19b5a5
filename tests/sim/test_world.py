"""StaticWorld: the precompiled check agrees with `disc_hits_grid` and `disc_hits_polygon`."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from spice.floor import load_map
from spice.floor.discs import disc_hits_grid, disc_hits_polygon
from spice.sim import SimError, StaticWorld

R = 0.22
MAPS = Path(__file__).resolve().parents[2] / "fixtures" / "maps"


Args = tuple[np.ndarray, float, tuple[float, ...], list[np.ndarray], bool]


def from_scratch(x: float, y: float, radius: float, args: Args) -> bool:
    blocked, res, origin, footprints, outside_blocked = args
    return disc_hits_grid(x, y, radius, blocked, res, origin, outside_blocked) or any(
        disc_hits_polygon(x, y, radius, c) for c in footprints
    )


def agrees(world: StaticWorld, x: float, y: float, args: Args) -> bool:
    """Equal answers, or the disc is within 1e-9 m of tangent (rounding decides either way)."""
    if world.hits(x, y) == from_scratch(x, y, world.radius, args):
        return True
    return from_scratch(x, y, world.radius - 1e-9, args) != from_scratch(
        x, y, world.radius + 1e-9, args
    )


def square(cx: float, cy: float, side: float, yaw: float) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    h = side / 2
    return np.array(
        [(cx + c * a - s * b, cy + s * a + c * b) for a, b in ((h, h), (-h, h), (-h, -h), (h, -h))]
    )


@settings(max_examples=60, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    density=st.sampled_from([0.0, 0.02, 0.1, 0.4]),
    radius=st.floats(0.02, 0.3),
    yaw=st.sampled_from([0.0, 0.0, 0.4, -2.0]),
    outside_blocked=st.booleans(),
    stations=st.integers(0, 3),
)
def test_hits_equals_the_from_scratch_checks(
    seed: int, density: float, radius: float, yaw: float, outside_blocked: bool, stations: int
) -> None:
    rng = np.random.default_rng(seed)
    blocked = rng.random((30, 40)) < density
    res, origin = 0.05, (0.3, -0.2, yaw)
    footprints = [
        square(
            rng.uniform(-0.5, 2.0), rng.uniform(-0.5, 2.0), rng.uniform(0.1, 1), rng.uniform(-3, 3)
        )
        for _ in range(stations)
    ]
    world = StaticWorld(blocked, res, origin, radius, footprints, outside_blocked)
    args: Args = (blocked, res, origin, footprints, outside_blocked)
    for x, y in rng.uniform(-1.0, 3.0, (200, 2)):
        assert agrees(world, float(x), float(y), args)


def test_hits_equals_disc_hits_grid_on_the_lab_map() -> None:
    lab = load_map(MAPS / "a4_lab.yaml")
    blocked = lab.data != 0
    world = StaticWorld(blocked, lab.resolution, lab.origin, R)
    rng = np.random.default_rng(11)
    xs = rng.uniform(-0.5, 10.0, 5000)
    ys = rng.uniform(-0.5, 7.0, 5000)
    answers = [world.hits(float(x), float(y)) for x, y in zip(xs, ys, strict=True)]
    assert 1000 < sum(answers) < 4000  # the sample is not trivially all free or all blocked
    for x, y, hit in zip(xs, ys, answers, strict=True):
        assert hit == disc_hits_grid(float(x), float(y), R, blocked, lab.resolution, lab.origin)


def test_safe_cells_are_safe_and_most_of_the_open_floor() -> None:
    blocked = np.zeros((100, 100), dtype=bool)
    blocked[40:60, 40:60] = True
    world = StaticWorld(blocked, 0.05, (0.0, 0.0), R, [square(1.0, 4.0, 1.0, 0.3)])
    safe = np.array(world._safe)
    assert not safe[40:60, 40:60].any()
    assert safe.mean() > 0.5
    for iy, ix in zip(*np.nonzero(safe), strict=True):
        # The cell's four corners bound where a disc centred in it can reach.
        for du, dv in ((0, 0), (1, 0), (0, 1), (1, 1)):
            x, y = (ix + du) * 0.05, (iy + dv) * 0.05
            assert not disc_hits_grid(x, y, R, blocked, 0.05, (0.0, 0.0))
            assert not disc_hits_polygon(x, y, R, square(1.0, 4.0, 1.0, 0.3))


def test_an_empty_grid_with_a_free_outside_hits_nothing() -> None:
    world = StaticWorld(np.zeros((5, 5), dtype=bool), 0.1, outside_blocked=False)
    assert not world.hits(-3.0, 7.0) and not world.hits(0.25, 0.25)
    assert StaticWorld(np.zeros((5, 5), dtype=bool), 0.1, radius=0.1).hits(0.05, 0.25)


def test_bad_arguments_raise_sim_error() -> None:
    with pytest.raises(SimError, match="2-D"):
        StaticWorld(np.zeros(5, dtype=bool), 0.05)
    with pytest.raises(SimError, match="resolution"):
        StaticWorld(np.zeros((5, 5), dtype=bool), 0.0)
    with pytest.raises(SimError, match="corners"):
        StaticWorld(np.zeros((5, 5), dtype=bool), 0.05, footprints=[[(0.0, 0.0), (1.0, 1.0)]])
