"""The floor at many instants from one pass over the log, for animations.

`read_snapshot` reads the log from the start for its one instant; a video
asking it for every frame would read the run again per frame (quadratic).
`FloorFold` keeps what a snapshot needs (each carrier's latest plan and
recent poses, every state, the STAP step, where dynamic queue points are) and
is fed the log once in time order; `floor_frames` snapshots it at each frame
time. Its snapshots are the ones `read_snapshot` gives (the tests compare
them), so a frame of `spice render` shows what `spice plot --at` would.
"""

from __future__ import annotations

from bisect import bisect_left
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass

import numpy as np

from spice.events import (
    Event,
    GoalReached,
    PlanEmitted,
    PlanFailed,
    Pose,
    QueueMoved,
    StateChanged,
    StepAdvanced,
)
from spice.log import LogReader
from spice.report._runview import _STALE_NS, TRAIL_NS, CarrierAt, Snapshot, Trace, _rest_of_plan

__all__ = ["FloorFold", "FloorFrame", "QueuePointAt", "floor_frames"]

#: The topics a frame needs; the rest of the log is not decoded.
TOPICS = (
    Pose.topic,
    PlanEmitted.topic,
    PlanFailed.topic,
    GoalReached.topic,
    StepAdvanced.topic,
    StateChanged.topic,
    QueueMoved.topic,
)


@dataclass(frozen=True, slots=True)
class QueuePointAt:
    """Where a dynamic queue point (fpsp-dq) was last moved to."""

    workstation: str
    slot: int
    x: float
    y: float
    theta: float


@dataclass(frozen=True)
class FloorFrame:
    """The floor at one frame time: the snapshot and the dynamic queue points."""

    snapshot: Snapshot
    queue_points: tuple[QueuePointAt, ...]


class _Poses:
    """One carrier's poses in time order, dropped once older than any trail needs."""

    __slots__ = ("t", "theta", "x", "y")

    def __init__(self) -> None:
        self.t: list[int] = []
        self.x: list[float] = []
        self.y: list[float] = []
        self.theta: list[float] = []

    def add(self, pose: Pose) -> None:
        self.t.append(pose.t_ns)
        self.x.append(pose.x)
        self.y.append(pose.y)
        self.theta.append(pose.theta)

    def forget_before(self, t_ns: int) -> None:
        cut = bisect_left(self.t, t_ns)
        if cut > 256:  # in batches: deleting a list's head copies the rest
            for column in (self.t, self.x, self.y, self.theta):
                del column[:cut]

    def trail(self, carrier: str, start_ns: int) -> Trace | None:
        """The poses from `start_ns` on (all of them are at or before the fold's time)."""
        first = bisect_left(self.t, start_ns)
        if first == len(self.t):
            return None
        return Trace(
            carrier,
            np.array(self.t[first:], dtype=np.int64),
            np.array(self.x[first:]),
            np.array(self.y[first:]),
            np.array(self.theta[first:]),
        )


class FloorFold:
    """The state of the floor, advanced one event at a time (events in log-time order)."""

    def __init__(self, stations: Iterable[str]) -> None:
        self._stations = sorted(stations)
        self._poses: dict[str, _Poses] = {}
        self._plans: dict[str, PlanEmitted] = {}
        self._states: dict[str, str] = {}
        self._queue: dict[tuple[str, int], QueuePointAt] = {}
        self._step = 0

    def apply(self, event: Event) -> None:
        """Fold one event in; events of other types change nothing."""
        if isinstance(event, Pose):
            self._poses.setdefault(event.carrier, _Poses()).add(event)
        elif isinstance(event, PlanEmitted):
            self._plans[event.carrier] = event
        elif isinstance(event, PlanFailed | GoalReached):
            self._plans.pop(event.carrier, None)  # that plan is over
        elif isinstance(event, StepAdvanced):
            self._step = event.step
        elif isinstance(event, StateChanged):
            self._states[event.source] = event.new
        elif isinstance(event, QueueMoved):
            key = (event.workstation, event.slot)
            self._queue[key] = QueuePointAt(key[0], key[1], event.x, event.y, event.theta)

    def frame(self, t_ns: int) -> FloorFrame:
        """The floor at `t_ns`, given every event up to and including `t_ns` was applied.

        Poses older than this frame's trail are dropped afterwards: frame times rise.
        """
        start = max(0, t_ns - TRAIL_NS)
        trails: dict[str, Trace] = {}
        for carrier in sorted(self._poses):
            trail = self._poses[carrier].trail(carrier, start)
            if trail is not None:
                trails[carrier] = trail
            self._poses[carrier].forget_before(start)
        carriers = tuple(
            CarrierAt(
                c,
                float(trail.x[-1]),
                float(trail.y[-1]),
                float(trail.theta[-1]),
                self._states.get(c, ""),
                _rest_of_plan(self._plans.get(c), self._step),
            )
            for c, trail in trails.items()
            if trail.t_ns[-1] >= t_ns - _STALE_NS
        )
        stations = {s: self._states.get(s, "") for s in self._stations}
        snapshot = Snapshot(t_ns, self._step, carriers, trails, stations)
        return FloorFrame(snapshot, tuple(self._queue[k] for k in sorted(self._queue)))


def floor_frames(
    log: LogReader, times_ns: Sequence[int], stations: Iterable[str]
) -> Iterator[FloorFrame]:
    """The floor at each of `times_ns` (rising), reading the log once up to the last."""
    if not times_ns:
        return
    fold = FloorFold(stations)
    events = log.events(list(TOPICS), 0, times_ns[-1] + 1)
    pending = next(events, None)
    for t_ns in times_ns:
        while pending is not None and pending.t_ns <= t_ns:
            fold.apply(pending)
            pending = next(events, None)
        yield fold.frame(t_ns)
