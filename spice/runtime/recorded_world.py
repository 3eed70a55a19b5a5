"""What a real run's state was at a time: the fold of an imported recording.

An imported recording (`spice import`) holds what the PolyBot stack said:
state transitions, task milestones, calls and visits matched to workstations,
poses. That is not the simulator's vocabulary (no queue points, goals or
workstation assignments), so the live system cannot fold it. `RecordedWorld`
folds it instead, into what a person and a fork need to know at a time: every
carrier's pose, state, task and the steps done on it, the workstation it is
at or queued for, every workstation's state and the carrier inside.

The workstation a queued carrier waited for is in no message before it is
called in; the recording says it later, so `RecordedWorld` is given the calls
of the whole recording (`calls_of`) and names, for a carrier enqueued at T,
the workstation that called it next. `spice state --at T` on an imported run
shows this fold; `spice replan --from T` starts the simulated world from it
(`spice.runtime.real_fork`).
"""

from __future__ import annotations

from bisect import bisect_left
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from itertools import takewhile
from typing import Any

from spice.events import (
    CarrierArrived,
    CarrierCalled,
    CarrierJoined,
    Event,
    Pose,
    ProcessingDone,
    ProcessingStarted,
    RecordedTransition,
    Registered,
    StateChanged,
    TaskAborted,
    TaskAssigned,
    TaskCompleted,
)
from spice.kernel.component import Component, applies
from spice.kernel.fold import Projection

__all__ = ["RecordedCarrier", "RecordedStation", "RecordedWorld", "calls_of", "world_at"]

_CARRIER_ROBOT = 5  # spice_msgs/msg/RobotType.CARRIER_ROBOT
_WORKSTATION_ONLY = frozenset({"READY_FOR_ROBOT", "ROBOT_ENTERING", "ROBOT_EXITING"})
#: Carrier states in which it has a workstation it is headed for, queued at or inside.
AT_STATION = ("REGISTER_WORK", "ENQUEUED", "ENTER_WORKSTATION", "PROCESSING", "PROCESS_DONE",
              "EXIT_WORKSTATION")  # fmt: skip
_QUEUED = ("REGISTER_WORK", "ENQUEUED")


@dataclass(slots=True)
class RecordedCarrier:
    """One real carrier as the recording has it at a time."""

    state: str = "STARTUP"
    pose: tuple[float, float, float] | None = None
    registered: bool = False
    task_id: int | None = None
    variant: str = ""
    done: list[str] = field(default_factory=list)
    """The steps processed on its product since its task started, in order."""
    called_by: str | None = None
    """The workstation that called it in (until it leaves READY/FIND)."""
    since_ns: int = 0
    """When it entered its current state."""


@dataclass(slots=True)
class RecordedStation:
    """One real workstation as the recording has it at a time."""

    kind: str = ""
    state: str = "STARTUP"
    current: str | None = None
    processing_since_ns: int | None = None


class RecordedWorld(Component):
    """The fold of an imported recording's events into its carriers and workstations."""

    name = "recorded_world"

    def __init__(self, calls: Mapping[str, Sequence[tuple[int, str]]] | None = None) -> None:
        """`calls`: every carrier's calls in the whole recording, (t_ns, workstation), sorted."""
        self.calls = dict(calls or {})
        self.carriers: dict[str, RecordedCarrier] = {}
        self.stations: dict[str, RecordedStation] = {}
        self.now_ns = 0

    def _carrier(self, cid: str) -> RecordedCarrier:
        return self.carriers.setdefault(cid, RecordedCarrier())

    @applies
    def _kind(self, event: RecordedTransition) -> None:
        if event.robot_type != _CARRIER_ROBOT and event.agent not in self.stations:
            self.stations[event.agent] = RecordedStation()

    @applies
    def _registered(self, event: Registered) -> None:
        if event.kind == "carrier":
            self._carrier(event.agent).registered = True
        else:
            self.stations.setdefault(event.agent, RecordedStation()).kind = event.kind

    @applies
    def _joined(self, event: CarrierJoined) -> None:
        self._carrier(event.carrier).pose = (event.x, event.y, event.theta)

    @applies(latest_wins=True)
    def _pose(self, event: Pose) -> None:
        if event.carrier not in self.stations:
            self._carrier(event.carrier).pose = (event.x, event.y, event.theta)

    @applies
    def _state(self, event: StateChanged) -> None:
        self.now_ns = max(self.now_ns, event.t_ns)
        station = self.stations.get(event.source)
        if station is not None or {event.old, event.new} & _WORKSTATION_ONLY:
            station = self.stations.setdefault(event.source, RecordedStation())
            station.state = event.new
            if event.new == "READY_FOR_ROBOT":
                station.current = station.processing_since_ns = None
            return
        c = self._carrier(event.source)
        c.state, c.since_ns = event.new, event.t_ns
        if event.new in ("READY_FOR_TASK", "FIND_WORKSTATION", "ERROR", "STARTUP"):
            c.called_by = None
        if event.new in ("READY_FOR_TASK", "STARTUP"):
            c.task_id, c.variant, c.done = None, "", []

    @applies
    def _task(self, event: TaskAssigned) -> None:
        c = self._carrier(event.carrier)
        c.task_id, c.variant, c.done = event.task_id, event.variant, []

    @applies
    def _ended(self, event: TaskCompleted | TaskAborted) -> None:
        c = self._carrier(event.carrier)
        c.task_id, c.variant, c.done = None, "", []

    @applies
    def _called(self, event: CarrierCalled) -> None:
        self._carrier(event.carrier).called_by = event.workstation
        self.stations.setdefault(event.workstation, RecordedStation()).current = event.carrier

    @applies
    def _arrived(self, event: CarrierArrived) -> None:
        station = self.stations.setdefault(event.workstation, RecordedStation())
        if event.at == "processing":
            station.current = event.carrier
        elif station.current == event.carrier:
            station.current = None

    @applies
    def _processing(self, event: ProcessingStarted) -> None:
        station = self.stations.setdefault(event.workstation, RecordedStation())
        station.processing_since_ns = event.t_ns
        if event.carrier:
            station.current = event.carrier

    @applies
    def _processed(self, event: ProcessingDone) -> None:
        station = self.stations.setdefault(event.workstation, RecordedStation())
        station.processing_since_ns = None
        if event.carrier and event.carrier in self.carriers:
            c = self.carriers[event.carrier]
            if c.task_id is not None:
                c.done.append(event.step)

    def renamed(self, names: Mapping[str, str]) -> RecordedWorld:
        """This world with its carriers' ids mapped by `names` (others kept), in place."""
        if not names or all(k == v for k, v in names.items()):
            return self

        def n(cid: str) -> str:
            return names.get(cid, cid)

        self.carriers = {n(c): v for c, v in self.carriers.items()}
        self.calls = {n(c): v for c, v in self.calls.items()}
        for station in self.stations.values():
            if station.current is not None:
                station.current = n(station.current)
        return self

    def target(self, cid: str) -> str | None:
        """The workstation a carrier is at or queued for, or None if the recording never says.

        Inside (called in): the one that called it. Queued: the next to call it, from the
        whole recording's calls.
        """
        c = self.carriers[cid]
        if c.state not in AT_STATION:
            return None
        if c.called_by is not None:
            return c.called_by
        calls = self.calls.get(cid, ())
        i = bisect_left(calls, (c.since_ns, ""))
        return calls[i][1] if i < len(calls) else None

    def queue_of(self, ws: str) -> list[str]:
        """The carriers queued for `ws` (registered there, not called in), first enqueued first."""
        queued = [
            (c.since_ns, cid)
            for cid, c in self.carriers.items()
            if c.state in _QUEUED and c.called_by is None and self.target(cid) == ws
        ]
        return [cid for _, cid in sorted(queued)]

    def describe(self, run_id: str, at_ns: int) -> dict[str, Any]:
        """This state as plain JSON-ready data, in the shape of `spice.runtime.state.describe`."""
        carriers = {}
        for cid in sorted(self.carriers):
            c = self.carriers[cid]
            pose = c.pose
            carriers[cid] = {
                "state": c.state,
                "pose": None if pose is None else {"x": pose[0], "y": pose[1], "theta": pose[2]},
                "task": None
                if c.task_id is None
                else {"id": c.task_id, "variant": c.variant or "?", "done": list(c.done)},
                "workstation": self.target(cid),
                "goal": None,
                "plan": None,
            }
        stations = {}
        for ws in sorted(self.stations):
            s = self.stations[ws]
            stations[ws] = {
                "state": s.state,
                "carrier": s.current,
                "queue": [{"slot": i, "carrier": c} for i, c in enumerate(self.queue_of(ws))],
            }
        return {
            "run_id": run_id,
            "t_s": at_ns / 1e9,
            "origin": "real",
            "stap_step": None,
            "carriers": carriers,
            "workstations": stations,
        }


def calls_of(events: Iterable[Event]) -> dict[str, list[tuple[int, str]]]:
    """Every carrier's calls into a workstation in a recording: (t_ns, workstation), sorted."""
    calls: dict[str, list[tuple[int, str]]] = {}
    for e in events:
        if isinstance(e, CarrierCalled):
            calls.setdefault(e.carrier, []).append((e.t_ns, e.workstation))
    return {c: sorted(v) for c, v in calls.items()}


def world_at(
    events: Sequence[Event],
    at_ns: int,
    calls: Mapping[str, Sequence[tuple[int, str]]] | None = None,
) -> RecordedWorld:
    """The recording's state after every event at or before `at_ns`, knowing the `calls`
    (by default those among `events`, which may go on past `at_ns`)."""
    world = RecordedWorld(calls_of(events) if calls is None else calls)
    Projection([world]).fold(takewhile(lambda e: e.t_ns <= at_ns, events))
    world.now_ns = at_ns
    return world
