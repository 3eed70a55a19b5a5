"""The control topics of a recording (state transitions, task data) as catalog events.

`build_control(messages)` takes every `spice_msgs/msg/RobotStateTransition`
and `spice_msgs/msg/TaskData` message of a bag (deserialized, in bag order)
and returns the events they stand for, each tied to the message it came from.
Times are bag times here; the importer moves them onto the run clock.

Per transition: a `RecordedTransition` (the message as it was) and a
`StateChanged` with SPICE's state names (`spice.ros2.states`). Per task
milestone: a `RecordedTaskData`, and `TaskAssigned` at `Task_start`,
`CarrierCalled` at `Enqueue_done`, `TaskCompleted` at `Task_done`,
`TaskAborted` at `Error` (`Enqueue_start` has no event of its own: a
`QueueAssigned` needs the queue slot and pose, which the message does not
carry). The recording names no product, so `variant` is empty and `stages`
is `()`; the task id is the message's `task_id`.

Which workstation a carrier was at is in no message; it follows from the
state sequences. A carrier's *visit* runs from its ENTER_WORKSTATION through
PROCESSING to the end of EXIT_WORKSTATION; a workstation's *cycle* from
ROBOT_ENTERING through PROCESSING and ROBOT_EXITING back to READY_FOR_ROBOT.
Both sides of one visit change state in reply to the same messages, so a
visit is matched to the cycle whose entering, processing and exit times are
all within `TOLERANCE_NS` of its own, the closest first (the sum of the
differences; ties by time, then name), each cycle once. Matched visits give
`CarrierArrived` (`processing`, `exit`) and the workstation's
`ProcessingStarted` / `ProcessingDone` their other party, `CarrierCalled` its
workstation (the visit entered within the tolerance of the call), and
`TaskCompleted.steps` the types of the workstations visited since the task
started. Without a match there is no `CarrierCalled` or `CarrierArrived`
(their workstation would be unknown) and the workstation's processing events
have an empty `carrier`.
"""

from __future__ import annotations

from bisect import bisect_left, bisect_right
from collections import Counter
from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any

from spice.events import (
    CarrierArrived,
    CarrierCalled,
    Event,
    ProcessingDone,
    ProcessingStarted,
    RecordedTaskData,
    RecordedTransition,
    StateChanged,
    TaskAborted,
    TaskAssigned,
    TaskCompleted,
)
from spice.ros2.states import CARRIER, kind_of, state_name

__all__ = ["TOLERANCE_NS", "Control", "ControlMessage", "build_control", "has_control_fields"]

#: How far apart the two sides of one carrier-workstation exchange may be recorded.
TOLERANCE_NS = 2_000_000_000
TASK_SOURCE = "task_data"
_MILESTONES = {
    s.lower(): s for s in ("Task_start", "Enqueue_start", "Enqueue_done", "Task_done", "Error")
}


@dataclass(frozen=True, slots=True)
class ControlMessage:
    """One deserialized control message: bag time, its index in the import, topic, body."""

    t: int
    index: int
    topic: str
    body: Any
    is_task: bool


@dataclass
class _Visit:
    carrier: str
    enter: int
    proc: int | None = None
    exit: int | None = None
    workstation: str = ""


@dataclass
class _Cycle:
    workstation: str
    enter: int
    proc: int | None = None
    done: int | None = None
    ready: int | None = None
    carrier: str = ""


@dataclass
class Control:
    """The events of the control topics and what they say about the agents."""

    events: list[tuple[int, int, Event]] = field(default_factory=list)
    """(bag time, message index, event), in bag order."""
    kinds: dict[str, str] = field(default_factory=dict)
    """Agent -> `carrier` or its workstation type, in the order first seen."""
    unknown_states: Counter[str] = field(default_factory=Counter)
    """Recorded state names that match none of the stack's, with how often."""
    unknown_milestones: Counter[str] = field(default_factory=Counter)


#: The fields of the two control messages the events are made from (a bag may carry
#: other definitions of these types: a message without them is kept raw, not mapped).
_FIELDS = {
    False: ("id.id", "id.robot_type.type", "old_state.internal_state", "old_state.state",
            "new_state.internal_state", "new_state.state"),
    True: ("robot_id.id", "robot_id.robot_type.type", "stamp.sec", "stamp.nanosec", "task_id",
           "task_state", "total_time"),
}  # fmt: skip
_TYPES = {"id": str, "internal_state": str, "task_state": str}


def has_control_fields(body: object, is_task: bool) -> bool:
    """Whether a deserialized message has every field of its kind that SPICE reads, with
    text where text is read and integers elsewhere."""
    for path in _FIELDS[is_task]:
        value = body
        for part in path.split("."):
            if not hasattr(value, part):
                return False
            value = getattr(value, part)
        wanted = _TYPES.get(path.rsplit(".", 1)[-1], int)
        if not isinstance(value, wanted) or (isinstance(value, bool) and wanted is int):
            return False
    return True


def build_control(messages: Iterable[ControlMessage]) -> Control:
    """The events of the control messages (in bag order); see the module docstring."""
    out = Control()
    visits: dict[str, list[_Visit]] = {}
    cycles: dict[str, list[_Cycle]] = {}
    pending: list[tuple[ControlMessage, str, str]] = []  # task messages needing the matching
    for m in messages:
        if m.is_task:
            _task(out, m, pending)
        else:
            _transition(out, m, visits, cycles)
    _match(visits, cycles)
    _derived(out, visits, cycles, pending)
    out.events.sort(key=lambda e: (e[0], e[1]))
    return out


def _kind(out: Control, agent: str, robot_type: int) -> str | None:
    kind = out.kinds.get(agent) or kind_of(robot_type)
    if kind is not None:
        out.kinds.setdefault(agent, kind)
    return kind


def _transition(
    out: Control,
    m: ControlMessage,
    visits: dict[str, list[_Visit]],
    cycles: dict[str, list[_Cycle]],
) -> None:
    b = m.body
    agent = b.id.id or m.topic.strip("/").split("/")[0]
    kind = _kind(out, agent, b.id.robot_type.type)
    old, old_known = state_name(b.old_state.internal_state, b.old_state.state, kind)
    new, new_known = state_name(b.new_state.internal_state, b.new_state.state, kind)
    for name, known in ((old, old_known), (new, new_known)):
        if not known:
            out.unknown_states[name] += 1
    raw = RecordedTransition(
        t_ns=m.t,
        source=agent,
        ros_topic=m.topic,
        agent=agent,
        robot_type=b.id.robot_type.type,
        old_state=b.old_state.state,
        old_internal=b.old_state.internal_state,
        new_state=b.new_state.state,
        new_internal=b.new_state.internal_state,
    )
    changed = StateChanged(t_ns=m.t, source=agent, old=old, new=new)
    out.events += [(m.t, m.index, raw), (m.t, m.index, changed)]
    if kind is None:
        out.kinds.setdefault(agent, CARRIER if new in _CARRIER_ONLY else "any")
        kind = out.kinds[agent]
    if kind == CARRIER:
        _carrier_step(visits.setdefault(agent, []), agent, m.t, old, new)
    else:
        _station_step(cycles.setdefault(agent, []), agent, m.t, old, new)


_CARRIER_ONLY = frozenset({"READY_FOR_TASK", "FIND_WORKSTATION", "ENQUEUED", "EXIT_WORKSTATION"})


def _carrier_step(visits: list[_Visit], carrier: str, t: int, old: str, new: str) -> None:
    current = visits[-1] if visits and visits[-1].exit is None else None
    if new == "ENTER_WORKSTATION":
        visits.append(_Visit(carrier, t))
    elif current is not None and new == "PROCESSING" and current.proc is None:
        current.proc = t
    elif current is not None and old == "EXIT_WORKSTATION":
        current.exit = t
    elif current is not None and new in ("ERROR", "STARTUP", "READY_FOR_TASK"):
        current.exit = -1  # given up: no exit arrival


def _station_step(cycles: list[_Cycle], station: str, t: int, old: str, new: str) -> None:
    current = cycles[-1] if cycles and cycles[-1].ready is None else None
    if new == "ROBOT_ENTERING":
        if current is not None:
            current.ready = -1  # called the next carrier before its exit was recorded
        cycles.append(_Cycle(station, t))
    elif old == "ROBOT_EXITING" and new in ("READY_FOR_ROBOT", "STARTUP"):
        # the end of the latest cycle that got as far as exiting (maybe recorded late)
        ended = next(
            (c for c in reversed(cycles) if c.done is not None and c.ready in (None, -1)), None
        )
        if ended is not None:
            ended.ready = t
    elif current is None:
        return
    elif new == "PROCESSING" and current.proc is None:
        current.proc = t
    elif old == "PROCESSING" and current.done is None:
        current.done = t
    if current is not None and current.ready is None and new in ("READY_FOR_ROBOT", "STARTUP"):
        current.ready = t


def _task(out: Control, m: ControlMessage, pending: list[tuple[ControlMessage, str, str]]) -> None:
    b = m.body
    carrier = b.robot_id.id
    _kind(out, carrier, b.robot_id.robot_type.type)
    out.kinds.setdefault(carrier, CARRIER)
    stamp = b.stamp.sec * 1_000_000_000 + b.stamp.nanosec
    out.events.append(
        (
            m.t,
            m.index,
            RecordedTaskData(
                t_ns=m.t,
                source=TASK_SOURCE,
                ros_topic=m.topic,
                carrier=carrier,
                robot_type=b.robot_id.robot_type.type,
                task_state=b.task_state,
                task_id=b.task_id,
                stamp_ns=stamp,
                total_time=b.total_time,
            ),
        )
    )
    milestone = _MILESTONES.get(b.task_state.strip().lower())
    common = {"t_ns": m.t, "source": TASK_SOURCE, "carrier": carrier}
    event: Event
    if milestone == "Task_start":
        event = TaskAssigned(**common, task_id=b.task_id, variant="", stages=())
        out.events.append((m.t, m.index, event))
    elif milestone == "Error":
        event = TaskAborted(**common, task_id=b.task_id, variant="", reason=b.task_state)
        out.events.append((m.t, m.index, event))
    elif milestone in ("Enqueue_done", "Task_done"):
        pending.append((m, carrier, milestone))
    elif milestone is None:
        out.unknown_milestones[b.task_state] += 1


def _match(visits: dict[str, list[_Visit]], cycles: dict[str, list[_Cycle]]) -> None:
    """Pair visits with cycles, closest first, each at most once."""
    every_cycle = sorted(
        (c for cs in cycles.values() for c in cs), key=lambda c: (c.enter, c.workstation)
    )
    enters = [c.enter for c in every_cycle]
    pairs: list[tuple[int, int, str, str, int, int]] = []
    for carrier, vs in sorted(visits.items()):
        for i, v in enumerate(vs):
            low = bisect_left(enters, v.enter - TOLERANCE_NS)
            high = bisect_right(enters, v.enter + TOLERANCE_NS)
            for j in range(low, high):
                c = every_cycle[j]
                cost = _cost(v, c)
                if cost is not None:
                    pairs.append((cost, v.enter, c.workstation, carrier, i, j))
    pairs.sort()
    taken_v: set[tuple[str, int]] = set()
    taken_c: set[int] = set()
    for _, _, _, carrier, i, j in pairs:
        if (carrier, i) in taken_v or j in taken_c:
            continue
        taken_v.add((carrier, i))
        taken_c.add(j)
        visit, cycle = visits[carrier][i], every_cycle[j]
        visit.workstation, cycle.carrier = cycle.workstation, carrier


def _cost(v: _Visit, c: _Cycle) -> int | None:
    total = 0
    for a, b in ((v.enter, c.enter), (v.proc, c.proc), (v.exit, c.ready)):
        if a is None or b is None or a < 0 or b < 0:
            continue
        if abs(a - b) > TOLERANCE_NS:
            return None
        total += abs(a - b)
    return total


def _derived(
    out: Control,
    visits: dict[str, list[_Visit]],
    cycles: dict[str, list[_Cycle]],
    pending: list[tuple[ControlMessage, str, str]],
) -> None:
    """The events that need the matching, each at the time of the message it comes from."""
    index_at = {(e.source, t): i for t, i, e in out.events if isinstance(e, StateChanged)}
    for carrier, vs in visits.items():
        for v in vs:
            for at, where in ((v.proc, "processing"), (v.exit, "exit")):
                if v.workstation and at is not None and at >= 0:
                    arrived = CarrierArrived(
                        t_ns=at,
                        source="import",
                        carrier=carrier,
                        workstation=v.workstation,
                        at=where,
                    )
                    out.events.append((at, index_at[carrier, at], arrived))
    for station, cs in cycles.items():
        step = out.kinds.get(station, "any")
        for c in cs:
            for at, cls in ((c.proc, ProcessingStarted), (c.done, ProcessingDone)):
                if at is not None and at >= 0:
                    work = cls(
                        t_ns=at, source="import", carrier=c.carrier, workstation=station, step=step
                    )
                    out.events.append((at, index_at[station, at], work))
    assigned: dict[tuple[str, int], list[int]] = {}
    for t, _, e in out.events:
        if isinstance(e, TaskAssigned):
            assigned.setdefault((e.carrier, e.task_id), []).append(t)
    for m, carrier, milestone in pending:
        event: Event
        vs = visits.get(carrier, [])
        if milestone == "Enqueue_done":
            near = [v for v in vs if abs(v.enter - m.t) <= TOLERANCE_NS]
            near.sort(key=lambda v: (abs(v.enter - m.t), v.enter))
            station = near[0].workstation if near else ""
            if not station:
                continue  # no visit to tie the call to: the RecordedTaskData keeps it
            event = CarrierCalled(
                t_ns=m.t, source=TASK_SOURCE, carrier=carrier, workstation=station
            )
        else:
            starts = assigned.get((carrier, m.body.task_id), [])
            begun = starts[bisect_right(starts, m.t) - 1] if bisect_right(starts, m.t) else -1
            steps = tuple(
                out.kinds.get(v.workstation, "any")
                for v in vs
                if v.workstation and v.exit is not None and begun < v.exit <= m.t
            )
            event = TaskCompleted(
                t_ns=m.t,
                source=TASK_SOURCE,
                carrier=carrier,
                task_id=m.body.task_id,
                variant="",
                steps=steps,
            )
        out.events.append((m.t, m.index, event))
