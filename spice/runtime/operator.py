"""The test operator of report 5.1.1: carriers are switched on one after another.

All carriers start from one shared pose. The report started the next robot
once the last one "has a plan to enter the first workstation"; here the next
carrier is switched on once the last one has registered (left STARTUP) and
every carrier is at least `CLEAR_DISTANCE` from the start pose, so two
carriers are never put on one spot. The ten minutes of the protocol are
timed from the moment the last carrier was switched on.

A floor too full to clear the start pose would never let every carrier
on; after `JOIN_LIMIT_NS` the protocol's clock starts with the carriers
that made it (the rest stay off, and the run's end says how many).

The carriers it switches on are the run's inputs: a re-planned run keeps
them as recorded instead of deciding them again.
"""

from __future__ import annotations

import math

from spice.events import CarrierJoined, Event, Pose, StateChanged
from spice.floor import Pose2D
from spice.runtime.component import Component, Emitted, applies

__all__ = ["CLEAR_DISTANCE", "JOIN_LIMIT_NS", "Operator"]

CLEAR_DISTANCE = 1.0
JOIN_LIMIT_NS = 600_000_000_000


class Operator(Component):
    """Switch carriers on at the start pose, one after another; source id `operator`."""

    name = "operator"

    def __init__(self, carriers: tuple[str, ...], start: Pose2D, duration_ns: int) -> None:
        self.to_join = carriers
        self.start = start
        self.duration_ns = duration_ns
        self.joined: list[str] = []
        self.states: dict[str, str] = {}
        self.xy: dict[str, tuple[float, float]] = {}
        self.all_joined_ns: int | None = None

    @property
    def end_ns(self) -> int:
        """When the run ends: the protocol's duration after the last carrier joined."""
        start = JOIN_LIMIT_NS if self.all_joined_ns is None else self.all_joined_ns
        return start + self.duration_ns

    def summary(self) -> str:
        """How many carriers were switched on, for the run's end."""
        return f"{len(self.joined)} of {len(self.to_join)} carriers switched on"

    @applies(CarrierJoined)
    def _joined(self, event: Event) -> None:
        assert isinstance(event, CarrierJoined)
        self.joined.append(event.carrier)
        self.states[event.carrier] = "STARTUP"
        self.xy[event.carrier] = (event.x, event.y)
        if len(self.joined) == len(self.to_join):
            self.all_joined_ns = event.t_ns

    @applies(Pose)
    def _pose(self, event: Event) -> None:
        assert isinstance(event, Pose)
        self.xy[event.carrier] = (event.x, event.y)

    @applies(StateChanged)
    def _state(self, event: Event) -> None:
        if event.source in self.states:
            assert isinstance(event, StateChanged)
            self.states[event.source] = event.new

    def tick(self, t_ns: int) -> Emitted:
        """Switch the next carrier on when the start pose is clear."""
        if len(self.joined) == len(self.to_join) or t_ns >= JOIN_LIMIT_NS:
            return ()
        if self.joined and self.states[self.joined[-1]] == "STARTUP":
            return ()
        for x, y in self.xy.values():
            if math.hypot(x - self.start.x, y - self.start.y) < CLEAR_DISTANCE:
                return ()
        carrier = self.to_join[len(self.joined)]
        s = self.start
        return (
            CarrierJoined(
                t_ns=t_ns, source=self.name, carrier=carrier, x=s.x, y=s.y, theta=s.theta
            ),
        )
