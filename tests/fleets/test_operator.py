"""The operator's rescues: a carrier stuck with a goal is lifted clear, somewhere else."""

from __future__ import annotations

import math

from spice.events import CarrierJoined, FaultInjected, GoalSet, Pose
from spice.fleets.operator import LIFT_MIN, STUCK_NS, Operator
from spice.floor import Pose2D
from tests.harness import Harness

_S = 1_000_000_000
SPOTS = ((1.0, 1.0), (3.0, 1.0), (1.2, 1.1))


def stuck_at(x: float, y: float) -> Harness:
    h = Harness([Operator(("c1",), Pose2D(5.0, 5.0), 600 * _S, rescue=SPOTS)])
    h.run_until(1)  # the operator switches c1 on
    assert [e.carrier for e in h.of(CarrierJoined)] == ["c1"]  # type: ignore[attr-defined]
    h.emit(GoalSet(t_ns=1, source="c1", carrier="c1", x=4.0, y=4.0, theta=0.0, purpose="queue"))
    h.emit(Pose(t_ns=1, source="sim", carrier="c1", x=x, y=y, theta=0.0))
    h.run_until(STUCK_NS + 2 * _S)
    return h


def test_a_carrier_stuck_on_a_rescue_spot_is_lifted_to_another_one() -> None:
    h = stuck_at(1.0, 1.0)
    lifts = h.of(FaultInjected)
    assert len(lifts) == 1 and lifts[0].kind == "moved_clear"  # type: ignore[attr-defined]
    landed = [p for p in h.of(Pose) if p.source == "operator"]
    assert len(landed) == 1
    spot = (landed[0].x, landed[0].y)  # type: ignore[attr-defined]
    assert spot == (3.0, 1.0)  # not where it stood, nor the spot 0.22 m from it
    assert math.dist(spot, (1.0, 1.0)) >= LIFT_MIN


def test_elsewhere_it_is_lifted_to_the_nearest_spot() -> None:
    h = stuck_at(2.0, 2.0)
    landed = [p for p in h.of(Pose) if p.source == "operator"]
    assert [(p.x, p.y) for p in landed] == [(1.2, 1.1)]  # type: ignore[attr-defined]
