"""The compiled queue point search gives what the numpy formulation gave, bit for bit."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from functools import cache

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from spice.floor import RasterFrame
from spice.scenario import load_scenario
from spice.traffic.queues.dynamic import QueueFloor, scenario_queue_floor
from spice.traffic.queues.kernel import pairwise_sum
from spice.traffic.queues.step import advance
from spice.traffic.queues.traffic import Traffic
from tests.traffic import queue_step_numpy as numpy_version


@cache
def lab() -> QueueFloor:
    return scenario_queue_floor(load_scenario("lab"))


@dataclass(frozen=True)
class _Turned(RasterFrame):
    """The lab's fields' frame, its origin moved and turned (the search must follow it)."""

    resolution: float
    origin: tuple[float, float, float]
    size: tuple[int, int]

    @property
    def shape(self) -> tuple[int, int]:
        return self.size


@given(st.integers(0, 300), st.integers(0, 2**32 - 1))
def test_pairwise_sum_adds_as_numpy_adds(n: int, seed: int) -> None:
    rng = np.random.default_rng(seed)
    values = rng.random(n) * rng.choice([1e-6, 1.0, 1e6], size=n)
    assert pairwise_sum(values, n) == np.add.reduce(values)
    rows = np.tile(values, (3, 1))  # the axis-1 sums of the search
    assert (rows.sum(axis=1) == pairwise_sum(values, n)).all()


def _points(floor: QueueFloor) -> tuple[np.ndarray, np.ndarray]:
    homes = floor.initial_points()
    xy = np.array([(p.x, p.y) for name in floor.fields for p in homes[name]])
    group = np.repeat(np.arange(len(floor.fields)), [len(homes[n]) for n in floor.fields])
    return xy, group


@settings(max_examples=120, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    carriers=st.integers(0, 12),
    paths=st.integers(0, 6),
    fixed=st.integers(0, 9),
    dt=st.sampled_from([0.3, 0.3, 0.1, 1.0, 4.0]),
    turned=st.booleans(),
)
def test_the_kernel_moves_points_where_the_numpy_search_did(
    seed: int, carriers: int, paths: int, fixed: int, dt: float, turned: bool
) -> None:
    floor = lab()
    first = next(iter(floor.fields.values()))
    frame: RasterFrame = first
    statics = floor.statics
    rng = np.random.default_rng(seed)
    home, group = _points(floor)
    xy = home + rng.normal(0.0, 0.2, home.shape)
    if turned:  # the same grid, elsewhere and turned: the points move with it
        yaw = float(rng.uniform(-math.pi, math.pi))
        frame = _Turned(first.resolution, (1.5, -0.5, yaw), first.shape)
        c, s = math.cos(yaw), math.sin(yaw)
        xy = np.column_stack(
            [1.5 + c * xy[:, 0] - s * xy[:, 1], -0.5 + s * xy[:, 0] + c * xy[:, 1]]
        )
    near = xy[rng.integers(0, len(xy), max(carriers, paths * 4, 1))]
    where = near[:carriers] + rng.normal(0.0, 0.5, (carriers, 2))
    lines = [near[rng.integers(0, len(near), int(rng.integers(1, 6)))] for _ in range(paths)]
    lines = [line + rng.normal(0.0, 0.3, line.shape) for line in lines]
    traffic = Traffic.of(
        where,
        lines,
        rng.integers(-1, len(floor.fields), carriers).tolist(),
        rng.integers(-1, len(floor.fields), paths).tolist(),
    )
    still = xy[:fixed] + rng.normal(0.0, 0.4, (fixed, 2))
    params = first.params
    if seed % 5 == 0:  # a repulsion switched off takes the kernel's other branch
        params = replace(params, path_repulsion=0.0, carrier_repulsion=0.0)
    reach = params.max_speed * dt
    compiled = advance(statics, frame, params, xy, group, still, traffic, reach)
    reference = numpy_version.advance(statics, frame, params, xy, group, still, traffic, reach)
    assert compiled.tobytes() == reference.tobytes()


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), paths=st.integers(0, 6))
def test_paths_cut_one_by_one_are_the_paths_cut_together(seed: int, paths: int) -> None:
    rng = np.random.default_rng(seed)
    lines = []
    for _ in range(paths):
        n = int(rng.integers(0, 12))
        # Grid paths: straight runs of cell steps, the case the merging is for.
        steps = rng.choice([-0.05, 0.0, 0.05], size=(n, 2))
        lines.append(np.cumsum(steps, axis=0) + rng.uniform(0.0, 5.0, 2))
    groups = rng.integers(-1, 4, paths).tolist()
    one_by_one = Traffic.of(np.zeros((2, 2)), lines, [0, 1], groups)
    together = numpy_version.traffic_of(np.zeros((2, 2)), lines, [0, 1], groups)
    for name in ("carriers", "carrier_group", "segments", "owner", "segment_group", "box"):
        a, b = getattr(one_by_one, name), getattr(together, name)
        assert a.shape == b.shape and a.tobytes() == b.tobytes(), name
