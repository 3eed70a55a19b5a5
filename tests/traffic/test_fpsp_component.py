"""FPSP in the live system: leaving a workstation, and after the operator's lift."""

from __future__ import annotations

import math

import numpy as np
import pytest

from spice.events import (
    CarrierJoined,
    Event,
    FaultInjected,
    GoalReached,
    GoalSet,
    PlanEmitted,
    Pose,
)
from spice.floor import CARRIER_RADIUS
from spice.floor.costmap import build_costmap
from spice.floor.discs import disc_hits_polygon
from spice.scenario import load_scenario
from spice.traffic.fpsp.component import EXIT_CLEARANCE, GOAL_TOLERANCE, FpspTraffic
from spice.traffic.fpsp.planner import FpspPlanner
from spice.traffic.stap.layout import stap_layout
from tests.harness import Harness

_S = 1_000_000_000
LAB = load_scenario("lab")
GEOMETRY = {ws.id: ws.geometry() for ws in LAB.workstations}


def traffic() -> Harness:
    layout = stap_layout(LAB)
    planner = FpspPlanner(build_costmap(LAB.floor_map(), GEOMETRY.values()))
    parking = tuple(layout.centre(c) for c in layout.parking)
    return Harness([FpspTraffic(planner, GEOMETRY, parking)])


def leave(h: Harness, ws: str) -> list[Event]:
    exit_ = GEOMETRY[ws].exit
    h.emit(CarrierJoined(t_ns=0, source="operator", carrier="c1", x=exit_.x, y=exit_.y, theta=0))
    return h.emit(
        GoalSet(t_ns=0, source="c1", carrier="c1", x=exit_.x, y=exit_.y, theta=0.0, purpose="exit")
    )


def test_a_carrier_that_has_left_a_workstation_is_clear_of_its_gantry() -> None:
    for ws, g in GEOMETRY.items():
        (plan,) = [e for e in leave(traffic(), ws) if isinstance(e, PlanEmitted)]
        end = plan.waypoints[-1]
        assert math.dist((end.x, end.y), (g.exit.x, g.exit.y)) == pytest.approx(EXIT_CLEARANCE)
        # Anywhere within the goal tolerance of the end, the carrier's disc is out.
        for k in range(16):
            a = 2 * math.pi * k / 16
            x, y = end.x + GOAL_TOLERANCE * math.cos(a), end.y + GOAL_TOLERANCE * math.sin(a)
            assert not disc_hits_polygon(x, y, CARRIER_RADIUS, np.asarray(g.footprint)), ws


def test_a_carrier_lifted_clear_while_leaving_has_left_where_it_landed() -> None:
    h = traffic()
    leave(h, "lid_cell")
    h.emit(FaultInjected(t_ns=_S, source="operator", target="c1", kind="moved_clear"))
    h.emit(Pose(t_ns=_S, source="operator", carrier="c1", x=4.25, y=2.75, theta=0.0))
    h.run_until(3 * _S)
    plans = [e for e in h.log if isinstance(e, PlanEmitted)]
    assert [(w.x, w.y) for w in plans[-1].waypoints] == [(4.25, 2.75)]  # not back to the exit
    assert [e.purpose for e in h.of(GoalReached)] == ["exit"]  # type: ignore[attr-defined]
