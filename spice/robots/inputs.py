"""The robots' poses as a run's inputs: joins, poses and lost robots, in the operator's place.

`RobotInputs` takes, at the start of each control period, the poses the bridge
received since the last one and makes them events of source `robots`: a robot's
first pose switches it on (`CarrierJoined` where it stands), every pose is a
`Pose`, a robot whose poses stopped for `silent_s` is disconnected
(`FaultInjected` `disconnect`: its carrier stops its heartbeats, the swarm manager
declares it lost, its task is aborted and handed on and its queue point freed, as
for a simulated disconnect), and one whose poses come back is reconnected.

These are a live run's only inputs: a replay feeds them back in this component's
place (`spice.runtime.feeds.InputFeed`) and re-derives every decision from them.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence

from spice.events import CarrierJoined, FaultInjected, Pose
from spice.kernel.component import Component, Emitted
from spice.robots.bridge import Received
from spice.sim.kinematics import wrap_angle

__all__ = ["SOURCE", "RobotInputs"]

#: The source of a live run's inputs.
SOURCE = "robots"
_S = 1_000_000_000


class RobotInputs(Component):
    """A live run's inputs from `poll` (the bridge's), for `carriers` (see the module)."""

    name = SOURCE

    def __init__(
        self,
        poll: Callable[[], Mapping[str, Received]],
        carriers: Sequence[str],
        *,
        silent_s: float = 2.0,
    ) -> None:
        self._poll = poll
        self._carriers = tuple(carriers)
        self._silent_ns = round(silent_s * _S)
        self._last: dict[str, tuple[int, Received]] = {}
        """Each robot's last pose: the period it came in, and the pose."""
        self._offline: set[str] = set()

    def tick(self, t_ns: int) -> Emitted:
        """The joins, poses and losses of this period's start."""
        got = self._poll()
        out: list[CarrierJoined | Pose | FaultInjected] = []
        for cid in self._carriers:
            pose = got.get(cid)
            last = self._last.get(cid)
            if pose is None:
                if (
                    last is not None
                    and cid not in self._offline
                    and t_ns - last[0] > self._silent_ns
                ):
                    self._offline.add(cid)
                    silent = (t_ns - last[0]) / _S
                    out.append(FaultInjected(t_ns=t_ns, source=self.name, target=cid,
                                             kind="disconnect",
                                             detail=f"no pose for {silent:.1f} s"))  # fmt: skip
                continue
            if last is None:
                out.append(CarrierJoined(t_ns=t_ns, source=self.name, carrier=cid, x=pose.x,
                                         y=pose.y, theta=pose.theta))  # fmt: skip
            elif cid in self._offline:
                self._offline.discard(cid)
                out.append(FaultInjected(t_ns=t_ns, source=self.name, target=cid,
                                         kind="reconnect", detail="poses again"))  # fmt: skip
            v, omega = _velocity(last[1] if last else None, pose)
            out.append(Pose(t_ns=t_ns, source=self.name, carrier=cid, x=pose.x, y=pose.y,
                            theta=pose.theta, v=v, omega=omega))  # fmt: skip
            self._last[cid] = (t_ns, pose)
        return out


def _velocity(before: Received | None, now: Received) -> tuple[float, float]:
    """(v, omega) between two poses by their stamps; zero for a first or repeated one."""
    if before is None or now.stamp_ns <= before.stamp_ns:
        return 0.0, 0.0
    dt = (now.stamp_ns - before.stamp_ns) / _S
    dx, dy = now.x - before.x, now.y - before.y
    ahead = dx * math.cos(before.theta) + dy * math.sin(before.theta)  # backwards is negative
    turn = wrap_angle(now.theta - before.theta)
    return ahead / dt, turn / dt
