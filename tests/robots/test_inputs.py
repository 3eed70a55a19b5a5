"""A live run's inputs: a robot's first pose switches it on, poses are logged as they came,
a robot gone silent is disconnected and one that comes back reconnected."""

from __future__ import annotations

import math

from spice.events import CarrierJoined, FaultInjected, Pose
from spice.robots.bridge import Received
from spice.robots.inputs import RobotInputs

_S = 1_000_000_000
_P = _S // 10


def _inputs(script: dict[int, dict[str, Received]]) -> tuple[RobotInputs, list[int]]:
    """Inputs polling `script` (period -> poses that came then), and the clock to tick by."""
    clock = [0]
    inputs = RobotInputs(lambda: script.get(clock[0], {}), ["polybot01", "polybot02"])
    return inputs, clock


def _pose(x: float, stamp_s: float, theta: float = 0.0) -> Received:
    return Received(x, 1.0, theta, round(stamp_s * _S), 0.0)


def test_first_pose_joins_then_poses_carry_their_speed() -> None:
    script = {0: {"polybot01": _pose(1.0, 100.0)}, _P: {"polybot01": _pose(1.03, 100.1)}}
    inputs, clock = _inputs(script)
    first = list(inputs.tick(0))
    assert [type(e) for e in first] == [CarrierJoined, Pose]
    joined = first[0]
    assert isinstance(joined, CarrierJoined)
    assert (joined.carrier, joined.x, joined.source) == ("polybot01", 1.0, "robots")
    clock[0] = _P
    (pose,) = inputs.tick(_P)
    assert isinstance(pose, Pose) and pose.t_ns == _P
    assert math.isclose(pose.v, 0.3) and pose.omega == 0.0  # 3 cm in 0.1 s of stamps
    clock[0] = 2 * _P
    assert list(inputs.tick(2 * _P)) == []  # nothing came: nothing logged


def test_a_silent_robot_is_disconnected_once_and_reconnected_when_it_poses() -> None:
    script = {0: {"polybot02": _pose(2.0, 10.0)}, 30 * _P: {"polybot02": _pose(2.0, 13.0)}}
    inputs, clock = _inputs(script)
    events = []
    for period in range(31):
        clock[0] = period * _P
        events += [(period, e) for e in inputs.tick(period * _P)]
    faults = [(p, e.kind) for p, e in events if isinstance(e, FaultInjected)]
    # Silent for more than 2 s: disconnected at the first period past it, once.
    assert faults == [(21, "disconnect"), (30, "reconnect")]
    assert [p for p, e in events if isinstance(e, Pose)] == [0, 30]
    assert [p for p, e in events if isinstance(e, CarrierJoined)] == [0]
