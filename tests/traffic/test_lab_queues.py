"""FPSP-DQ's queue points as the lab's code moved them (spice.traffic.queues.lab_field)."""

from __future__ import annotations

import math
from functools import cache

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from spice.events import QueueAssigned, QueueMoved
from spice.floor import Pose2D
from spice.kernel.config import RunConfig
from spice.runtime.assemble import assemble, scenario_of
from spice.traffic.queues.component import DynamicQueues
from spice.traffic.queues.dynamic import QueueFloor
from spice.traffic.queues.lab_field import (
    LAB_SLOPES,
    PERIOD_NS,
    LabQueueFloor,
    attraction,
    ring_cost,
)
from tests.harness import Harness
from tests.traffic import lab_queue_numpy

_S = 1_000_000_000


@cache
def floor() -> LabQueueFloor:
    scenario = scenario_of(RunConfig(strategy="fpsp-dq", profile="lab"))
    return LabQueueFloor(scenario.floor_map(), {w.id: w.geometry() for w in scenario.workstations})


def test_the_rings_cost_what_the_labs_code_computes() -> None:
    # floor(0.5 * 400 / (1 + 0.05 k)^2): 181 next to a source, 50 at 1 m, none below 5.
    assert ring_cost([1, 20, 106, 107], 400.0).tolist() == [181, 50, 5, 0]
    assert ring_cost([0], 270.0).tolist() == ring_cost([2], 270.0).tolist()  # the source
    assert ring_cost([1], 4000.0).tolist() == [255]
    # 0.5 * 0.048 * d^2 beyond 5 cells; within, 5 * 0.048 * d - 0.6, below 0 at the entry.
    assert attraction([10.0, 40.0, 5.0, 1.0], 0.048).tolist() == [2, 38, 0, -1]


def test_the_entry_costs_most_and_the_floor_is_cheaper_further_out() -> None:
    f = floor()
    for st_ in f.stations.values():
        ex, ey = st_.entry_cell
        assert st_.static[ey, ex] >= 250  # on the gantry's lethal edge, less the pull
        assert st_.static.min() < 100
        assert st_.static.max() <= 254


def _settle(
    steps: int = 30,
    carriers: dict[str, tuple[float, float]] | None = None,
    queued: dict[tuple[str, int], str] | None = None,
) -> dict[str, tuple[Pose2D, ...]]:
    points = floor().initial_points()
    for _ in range(steps):
        points = floor().step(points, PERIOD_NS / 1e9, carriers or {}, queued=queued)
    return points


def test_points_settle_apart_inside_the_floor_facing_their_entry() -> None:
    f = floor()
    settled = _settle()
    assert settled == _settle()  # pure
    for ws, points in settled.items():
        entry = f.stations[ws].entry
        assert len({(p.x, p.y) for p in points}) == len(points), ws  # never one cell twice
        for p in points:
            ix, iy = f._cell(p.x, p.y)
            assert f.viable[iy, ix]
            assert math.isclose(p.theta, math.atan2(entry.y - p.y, entry.x - p.x))
            assert math.dist((p.x, p.y), (entry.x, entry.y)) > 0.125  # off the lethal entry


def test_a_carrier_pushes_every_point_but_the_one_it_holds() -> None:
    settled = _settle()
    for ws in sorted(settled):
        p = settled[ws][0]
        carrier = {"c1": (p.x + 0.1, p.y)}
        pushed = floor().step({ws: (p,)}, 1.2, carrier)[ws][0]
        held = floor().step({ws: (p,)}, 1.2, carrier, queued={(ws, 0): "c1"})[ws][0]
        assert (held.x, held.y) == (p.x, p.y), ws  # settled, and its own carrier is no push
        assert math.dist((pushed.x, pushed.y), carrier["c1"]) > 0.1 + 1e-9, ws


@settings(max_examples=20, deadline=None)
@given(st.integers(min_value=0, max_value=3), st.floats(min_value=-0.5, max_value=0.5))
def test_a_point_moves_at_most_twelve_cells_a_step(slot: int, dx: float) -> None:
    f = floor()
    ws = sorted(f.stations)[slot]
    start = f.initial_points()
    x, y = start[ws][0].x, start[ws][0].y
    moved = f.step(start, 1.2, {"c9": (x + dx, y)})
    for name, points in moved.items():
        for a, b in zip(start[name], points, strict=True):
            assert abs(a.x - b.x) <= 12 * 0.05 + 1e-9 and abs(a.y - b.y) <= 12 * 0.05 + 1e-9


def test_the_lab_profile_moves_fpsp_dq_points_every_1_2_s_and_ideal_at_3_hz() -> None:
    def queues(profile: str) -> DynamicQueues:
        system = assemble(RunConfig(strategy="fpsp-dq", carriers=2, profile=profile))
        (found,) = [c for c in system.components if isinstance(c, DynamicQueues)]
        return found

    lab, ideal = queues("lab"), queues("ideal")
    assert isinstance(lab.floor, LabQueueFloor) and lab.period_ns == PERIOD_NS
    assert isinstance(ideal.floor, QueueFloor) and ideal.period_ns == 300_000_000
    h = Harness([lab])
    p = floor().initial_points()["lid_cell"][0]
    h.emit(
        QueueAssigned(
            t_ns=0,
            source="lid_cell",
            carrier="c1",
            workstation="lid_cell",
            slot=0,
            x=p.x,
            y=p.y,
            theta=p.theta,
        )
    )
    assert lab.queued == {("lid_cell", 0): "c1"}
    h.run_until(5 * _S)
    times = sorted({e.t_ns for e in h.of(QueueMoved)})
    assert times[0] == 0 and all(t % PERIOD_NS == 0 for t in times)  # announced, then moves
    assert (
        LAB_SLOPES["attraction"] == 0.048
        and np.isfinite(lab.floor.stations["lid_cell"].static).all()
    )


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), carriers=st.integers(0, 7), paths=st.integers(0, 5))
def test_the_compiled_search_moves_points_where_the_numpy_one_did(
    seed: int, carriers: int, paths: int
) -> None:
    lab = floor()
    rng = np.random.default_rng(seed)
    homes = lab.initial_points()
    points = {
        ws: tuple(Pose2D(p.x + rng.normal(0, 0.4), p.y + rng.normal(0, 0.4)) for p in pts)
        for ws, pts in homes.items()
    }
    spots = [p for pts in points.values() for p in pts]
    names = [f"c{k}" for k in range(carriers)]
    where = {
        c: (spots[k % len(spots)].x + rng.normal(0, 0.6), spots[k % len(spots)].y)
        for k, c in enumerate(names)
    }
    lanes = {
        f"c{k}": np.array([(p.x, p.y) for p in rng.choice(spots, int(rng.integers(1, 6)))])
        for k in range(paths)
    }
    queued = {
        (ws, slot): names[int(rng.integers(0, carriers))]
        for ws, pts in points.items()
        for slot in range(len(pts))
        if carriers and rng.random() < 0.4
    }
    compiled = lab.step(points, PERIOD_NS / 1e9, where, lanes, queued=queued)
    assert compiled == lab_queue_numpy.step(lab, points, where, lanes, queued)
