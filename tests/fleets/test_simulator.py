"""The simulator component: gantries are solid to carriers not called in; contacts are events."""

from __future__ import annotations

import numpy as np

from spice.events import (
    CarrierCalled,
    CarrierJoined,
    Contact,
    GoalSet,
    PlanEmitted,
    PlanFailed,
    Pose,
    Waypoint,
)
from spice.fleets.simulator import Simulator, World
from spice.floor import workstation_geometry
from spice.floor.discs import disc_hits_polygon
from spice.kernel.strategies import plan_kinds
from tests.harness import Harness

_S = 1_000_000_000


def open_floor() -> tuple[World, np.ndarray]:
    blocked = np.zeros((100, 100), dtype=bool)  # 5 m x 5 m at 0.05 m, no walls
    blocked[0, :] = blocked[-1, :] = blocked[:, 0] = blocked[:, -1] = True
    gantry = np.asarray(workstation_geometry(2.5, 2.5, 0.0).footprint)
    return World(blocked, 0.05, (0.0, 0.0), (("ws", gantry),)), gantry


def drive_into_the_gantry(called: bool) -> tuple[Harness, np.ndarray]:
    world, gantry = open_floor()
    h = Harness([Simulator(world, ["c1"], seed=1, period_ns=100_000_000, plan_kinds=plan_kinds())])
    h.emit(CarrierJoined(t_ns=0, source="operator", carrier="c1", x=1.0, y=2.5, theta=0.0))
    if called:
        h.emit(CarrierCalled(t_ns=0, source="ws", carrier="c1", workstation="ws"))
    h.emit(
        GoalSet(t_ns=0, source="c1", carrier="c1", x=2.5, y=2.5, theta=0.0, purpose="processing")
    )
    h.emit(
        PlanEmitted(
            t_ns=0,
            source="stap",
            carrier="c1",
            planner="stap",
            start_step=0,
            waypoints=(Waypoint(x=2.5, y=2.5),),
        )
    )
    h.run_until(20 * _S)
    return h, gantry


def test_a_gantry_stops_a_carrier_it_did_not_call() -> None:
    h, gantry = drive_into_the_gantry(called=False)
    poses = h.of(Pose)
    assert poses and not any(disc_hits_polygon(p.x, p.y, 0.22, gantry) for p in poses)  # type: ignore[attr-defined]
    assert h.of(Contact) == []  # the report's gantries were virtual: no collision with them


def test_the_called_carrier_drives_in() -> None:
    h, _ = drive_into_the_gantry(called=True)
    last = h.of(Pose)[-1]
    assert abs(last.x - 2.5) < 0.1 and abs(last.y - 2.5) < 0.1  # type: ignore[attr-defined]
    assert h.of(Contact) == []


def test_a_wall_contact_is_one_event_until_the_carrier_is_clear() -> None:
    world, _ = open_floor()
    h = Harness([Simulator(world, ["c1"], seed=1, period_ns=100_000_000, plan_kinds=plan_kinds())])
    h.emit(CarrierJoined(t_ns=0, source="operator", carrier="c1", x=1.0, y=1.0, theta=np.pi))
    h.emit(GoalSet(t_ns=0, source="c1", carrier="c1", x=0.0, y=1.0, theta=0.0, purpose="park"))
    h.emit(
        PlanEmitted(
            t_ns=0,
            source="stap",
            carrier="c1",
            planner="stap",
            start_step=0,
            waypoints=(Waypoint(x=0.0, y=1.0),),
        )
    )
    h.run_until(10 * _S)
    walls = [c for c in h.of(Contact) if c.b == "wall"]  # type: ignore[attr-defined]
    assert len(walls) == 1 and walls[0].a == "c1"  # type: ignore[attr-defined]
    assert min(p.x for p in h.of(Pose)) >= 0.05 + 0.22 - 1e-9  # type: ignore[attr-defined]


def test_a_spatial_plan_is_followed_and_a_carrier_ahead_stops_it() -> None:
    world, _ = open_floor()
    h = Harness(
        [Simulator(world, ["c1", "c2"], seed=1, period_ns=100_000_000, plan_kinds=plan_kinds())]
    )
    h.emit(CarrierJoined(t_ns=0, source="operator", carrier="c1", x=0.5, y=1.0, theta=0.0))
    h.emit(CarrierJoined(t_ns=0, source="operator", carrier="c2", x=3.0, y=1.0, theta=0.0))
    path = tuple(Waypoint(x=0.5 + 0.05 * i, y=1.0) for i in range(71))  # to (4.0, 1.0)
    h.emit(GoalSet(t_ns=0, source="c1", carrier="c1", x=4.0, y=1.0, theta=0.0, purpose="queue"))
    h.emit(
        PlanEmitted(
            t_ns=0, source="fpsp", carrier="c1", planner="fpsp", start_step=0, waypoints=path
        )
    )
    h.run_until(15 * _S)
    c1 = [p for p in h.of(Pose) if p.carrier == "c1"]  # type: ignore[attr-defined]
    assert max(p.x for p in c1) < 3.0 - 0.44  # stopped behind c2, never touching it
    assert max(p.x for p in c1) > 2.0  # but it drove
    assert all(abs(p.y - 1.0) < 0.05 for p in c1)
    assert h.of(Contact) == []


def test_a_carrier_told_to_wait_stops_instead_of_following_its_old_path() -> None:
    world, _ = open_floor()
    h = Harness([Simulator(world, ["c1"], seed=1, period_ns=100_000_000, plan_kinds=plan_kinds())])
    h.emit(CarrierJoined(t_ns=0, source="operator", carrier="c1", x=0.5, y=1.0, theta=0.0))
    path = tuple(Waypoint(x=0.5 + 0.05 * i, y=1.0) for i in range(71))  # to (4.0, 1.0)
    h.emit(GoalSet(t_ns=0, source="c1", carrier="c1", x=4.0, y=1.0, theta=0.0, purpose="queue"))
    h.emit(
        PlanEmitted(
            t_ns=0, source="fpsp", carrier="c1", planner="fpsp", start_step=0, waypoints=path
        )
    )
    h.run_until(3 * _S)
    h.emit(PlanFailed(t_ns=3 * _S, source="fpsp", carrier="c1", planner="fpsp", reason="wait"))
    at_wait = h.of(Pose)[-1].x  # type: ignore[attr-defined]
    h.run_until(10 * _S)
    last = h.of(Pose)[-1]
    assert 1.0 < at_wait < 2.0  # it was under way
    assert last.x - at_wait < 0.2  # braked to a stop within its braking distance
    assert abs(last.v) < 1e-9  # type: ignore[attr-defined]
