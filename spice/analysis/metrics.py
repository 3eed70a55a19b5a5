"""The metrics of report section 5.2.1, computed from a run's event log alone.

A fold: `MetricsState.apply` takes the events one at a time in log order and
keeps only what the metrics need; `MetricsState.finish(start_ns, end_ns)`
turns that into the `Metrics` of one window. `compute_metrics` and
`metrics_of_log` choose the window and run the fold.

Contract (a second implementation, in SQL, is tested against this text).
Times are the events' `t_ns` (run clock, integer ns); durations are reported
in seconds (ns / 1e9), occupancy in percent. "Before", "latest" and "next"
mean in log order: by `t_ns`, ties in the order the events were written.

- **Window** [start, end], both ends included ("in the window": start <= t <= end).
  end = `t_ns` of the first `RunEnded`, else of the last message of the log
  (a crashed run). first = `t_ns` of the first message (the `RunStarted`).
  With `last_s` = L: start = max(first, end - round(L * 1e9)); with L = None
  (or L larger than the run) start = first. Events after end count nowhere.
- **tasks_completed**: `TaskCompleted` events in the window.
- **mean_task_time_s**: over those `TaskCompleted` that have a `TaskAssigned`
  of the same `carrier` and `task_id` before them, the mean of (t of the
  completion - t of the latest such assignment), which may lie before the
  window. A completion without an assignment counts in `tasks_completed`
  only. None if there is nothing to average.
- **mean_cycle_time_s** (report: from leaving the queue point until the exit):
  over the `CarrierArrived` with `at == "exit"` in the window that have a
  `CarrierCalled` of the same `carrier` and `workstation` before them, the mean
  of (t of the arrival - t of the latest such call). None if none.
- **mean_occupancy_pct**: the workstations are the `agent` of every
  `Registered` with `kind != "carrier"` and the `source` of every
  `StateChanged` whose `old` or `new` is a workstation-only state
  (READY_FOR_ROBOT, ROBOT_ENTERING, ROBOT_EXITING). A workstation's state is
  STARTUP before its first `StateChanged` and then the `new` of its latest one.
  Its occupancy is 100 * (ns of [start, end] in which its state is neither
  READY_FOR_ROBOT nor STARTUP) / (end - start). The mean is over workstations,
  unweighted; None if there is no workstation or end == start.
- **mean_enqueued_time_s**: an ENQUEUED interval runs from a `StateChanged`
  with `new == "ENQUEUED"` to the next `StateChanged` of the same `source`
  (whatever its states). The mean of their lengths over the intervals whose
  end is in the window; intervals still open at the end are left out. None if none.
- **contacts**: `Contact` events in the window.
- **errors**: `StateChanged` events in the window with `new == "ERROR"` and
  `old != "ERROR"` (ERROR is a carrier state only).
- **tasks_aborted**: `TaskAborted` events in the window: a carrier's ERROR or
  restart dropped its task, or the task allocator wrote off the task of a
  carrier the swarm manager lost.

`Metrics.per_carrier` (Python only) counts the same things per carrier, for the
agents registered with kind "carrier" and the carriers of every completion,
paired exit arrival, ended ENQUEUED interval and error of the whole run; a
contact counts for each of `a` and `b` that is one of them.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Iterable
from itertools import pairwise
from typing import Any

from spice.analysis._result import CarrierCounts, Metrics
from spice.errors import UsageError
from spice.events import (
    CarrierArrived,
    CarrierCalled,
    Contact,
    Event,
    Registered,
    RunEnded,
    StateChanged,
    TaskAborted,
    TaskAssigned,
    TaskCompleted,
)
from spice.log import LogReader

__all__ = ["TOPICS", "MetricsState", "compute_metrics", "metrics_of_log", "metrics_of_reader"]

_NS = 1_000_000_000
_IDLE = frozenset({"READY_FOR_ROBOT", "STARTUP"})
_WORKSTATION_ONLY = frozenset({"READY_FOR_ROBOT", "ROBOT_ENTERING", "ROBOT_EXITING"})


class MetricsState:
    """The fold's accumulator: what the metrics need from the events applied so far.

    It is updated in place rather than copied per event: a 10-minute run has
    tens of thousands of events and a copy per event would make the fold
    quadratic. Events of a type it has no handler for (`Pose`, `Heartbeat`,
    ...) leave it unchanged after one dict lookup. It keeps only times and
    ids, never the events, and decides nothing about the window until `finish`.
    """

    __slots__ = (
        "_aborted",
        "_assigned",
        "_called",
        "_carriers",
        "_changes",
        "_contacts",
        "_cycles",
        "_enqueued",
        "_entered",
        "_errors",
        "_tasks",
        "_workstations",
        "ended_ns",
    )

    def __init__(self) -> None:
        self.ended_ns: int | None = None
        """`t_ns` of the first `RunEnded`, once seen."""
        self._assigned: dict[tuple[str, int], int] = {}  # (carrier, task_id) -> latest t
        self._called: dict[tuple[str, str], int] = {}  # (carrier, workstation) -> latest t
        self._entered: dict[str, int] = {}  # source -> t of its open ENQUEUED interval
        self._changes: dict[str, list[tuple[int, bool]]] = {}  # source -> (t, busy after)
        self._tasks: list[tuple[int, str, int | None]] = []  # (t, carrier, assigned t)
        self._cycles: list[tuple[int, str, int]] = []  # (exit t, carrier, called t)
        self._enqueued: list[tuple[int, str, int]] = []  # (end t, carrier, start t)
        self._errors: list[tuple[int, str]] = []
        self._aborted: list[int] = []
        self._contacts: list[tuple[int, str, str]] = []
        self._workstations: set[str] = set()
        self._carriers: set[str] = set()

    def apply(self, event: Event) -> None:
        """Take one event, the next in log order."""
        handler = _HANDLERS.get(type(event))
        if handler is not None:
            handler(self, event)

    def finish(self, start_ns: int, end_ns: int) -> Metrics:
        """The metrics of the window [start_ns, end_ns] of the events applied so far."""

        def inside(t: int) -> bool:
            return start_ns <= t <= end_ns

        tasks = [c for t, c, _ in self._tasks if inside(t)]
        task_ns = [t - a for t, _, a in self._tasks if inside(t) and a is not None]
        cycles = [(c, t - called) for t, c, called in self._cycles if inside(t)]
        enqueued = [(c, t - begun) for t, c, begun in self._enqueued if inside(t)]
        errors = [c for t, c in self._errors if inside(t)]
        contacts = [(a, b) for t, a, b in self._contacts if inside(t)]
        occupancy = self._occupancy(start_ns, end_ns)
        carriers = self._carriers.union(
            (c for _, c, _ in self._tasks),
            (c for _, c, _ in self._cycles),
            (c for _, c, _ in self._enqueued),
            (c for _, c in self._errors),
        )
        per_carrier = {
            carrier: CarrierCounts(
                tasks_completed=tasks.count(carrier),
                cycles=sum(c == carrier for c, _ in cycles),
                enqueued=sum(c == carrier for c, _ in enqueued),
                errors=errors.count(carrier),
                contacts=sum(carrier in pair for pair in contacts),
            )
            for carrier in sorted(carriers)
        }
        return Metrics(
            tasks_completed=len(tasks),
            mean_task_time_s=_mean_s(task_ns),
            mean_cycle_time_s=_mean_s([d for _, d in cycles]),
            mean_occupancy_pct=_mean(list(occupancy.values())),
            mean_enqueued_time_s=_mean_s([d for _, d in enqueued]),
            contacts=len(contacts),
            errors=len(errors),
            tasks_aborted=sum(inside(t) for t in self._aborted),
            window_s=(start_ns / _NS, end_ns / _NS),
            per_workstation=occupancy,
            per_carrier=per_carrier,
        )

    def _occupancy(self, start_ns: int, end_ns: int) -> dict[str, float]:
        length = end_ns - start_ns
        if length <= 0:
            return {}
        return {
            ws: 100.0 * _busy_ns(self._changes.get(ws, []), start_ns, end_ns) / length
            for ws in sorted(self._workstations)
        }

    # -- one handler per event type -------------------------------------------

    def _on_run_ended(self, e: RunEnded) -> None:
        if self.ended_ns is None:
            self.ended_ns = e.t_ns

    def _on_registered(self, e: Registered) -> None:
        (self._carriers if e.kind == "carrier" else self._workstations).add(e.agent)

    def _on_state_changed(self, e: StateChanged) -> None:
        source, t = e.source, e.t_ns
        begun = self._entered.pop(source, None)
        if begun is not None:
            self._enqueued.append((t, source, begun))
        if e.new == "ENQUEUED":
            self._entered[source] = t
        elif e.new == "ERROR" and e.old != "ERROR":
            self._errors.append((t, source))
        if e.new in _WORKSTATION_ONLY or e.old in _WORKSTATION_ONLY:
            self._workstations.add(source)
        self._changes.setdefault(source, []).append((t, e.new not in _IDLE))

    def _on_task_assigned(self, e: TaskAssigned) -> None:
        self._assigned[e.carrier, e.task_id] = e.t_ns

    def _on_task_completed(self, e: TaskCompleted) -> None:
        self._tasks.append((e.t_ns, e.carrier, self._assigned.get((e.carrier, e.task_id))))

    def _on_carrier_called(self, e: CarrierCalled) -> None:
        self._called[e.carrier, e.workstation] = e.t_ns

    def _on_carrier_arrived(self, e: CarrierArrived) -> None:
        called = self._called.get((e.carrier, e.workstation))
        if e.at == "exit" and called is not None:
            self._cycles.append((e.t_ns, e.carrier, called))

    def _on_contact(self, e: Contact) -> None:
        self._contacts.append((e.t_ns, e.a, e.b))

    def _on_task_aborted(self, e: TaskAborted) -> None:
        self._aborted.append(e.t_ns)


_HANDLERS: dict[type[Event], Callable[[MetricsState, Any], None]] = {
    RunEnded: MetricsState._on_run_ended,
    Registered: MetricsState._on_registered,
    StateChanged: MetricsState._on_state_changed,
    TaskAssigned: MetricsState._on_task_assigned,
    TaskCompleted: MetricsState._on_task_completed,
    CarrierCalled: MetricsState._on_carrier_called,
    CarrierArrived: MetricsState._on_carrier_arrived,
    Contact: MetricsState._on_contact,
    TaskAborted: MetricsState._on_task_aborted,
}

#: The topics the metrics read; every other topic can be skipped unread.
TOPICS: tuple[str, ...] = tuple(cls.topic for cls in _HANDLERS)


def compute_metrics(events: Iterable[Event], last_s: float | None = 600.0) -> Metrics:
    """The metrics of a run's events (in log order) over its last `last_s` seconds.

    `last_s=None` means the whole run; the default is the report's 10 minutes.
    """
    _check_last(last_s)
    state = MetricsState()
    apply = state.apply
    first = last = None
    for event in events:
        apply(event)
        last = event.t_ns
        if first is None:
            first = last
    if first is None or last is None:
        return state.finish(0, 0)
    return state.finish(*_window(first, last, state.ended_ns, last_s))


def metrics_of_reader(log: LogReader, last_s: float | None = 600.0) -> Metrics:
    """The metrics of an open log, reading only `TOPICS`; see `compute_metrics`.

    A log that was not closed cleanly gives the metrics of its readable part
    (`log.clean` and `log.report` tell the caller).
    """
    _check_last(last_s)
    state = MetricsState()
    apply = state.apply
    last_read = -1
    for event in log.events(list(TOPICS)):
        apply(event)
        last_read = event.t_ns
    # The first and last message of any topic bound the run, Poses included.
    span = log.time_range()
    if span is None:
        return state.finish(0, 0)
    first, last = span
    if log.report.corrupt_at is not None and last_read >= 0:
        last = min(last, last_read)  # the summary's range runs past the readable prefix
    return state.finish(*_window(first, last, state.ended_ns, last_s))


def metrics_of_log(path: str | os.PathLike[str], last_s: float | None = 600.0) -> Metrics:
    """The metrics of the MCAP log at `path`; see `compute_metrics`."""
    with LogReader(path) as log:
        return metrics_of_reader(log, last_s)


def _check_last(last_s: float | None) -> None:
    if last_s is not None and not last_s > 0:  # also refuses NaN
        raise UsageError(
            f"last_s={last_s!r} is not a window length; "
            "give seconds above 0, or None for the whole run"
        )


def _window(first: int, last: int, ended: int | None, last_s: float | None) -> tuple[int, int]:
    end = last if ended is None else ended
    start = first
    if last_s is not None and not math.isinf(last_s):
        start = max(first, end - round(last_s * _NS))
    return min(start, end), end


def _busy_ns(changes: list[tuple[int, bool]], start: int, end: int) -> int:
    """Ns of [start, end] spent busy; each change holds until the next (the last, until end)."""
    total = 0
    for (t, busy), (stop, _) in pairwise([*changes, (end, False)]):
        if busy:
            total += max(0, min(stop, end) - max(t, start))
    return total


def _mean(values: list[float]) -> float | None:
    return sum(values) / len(values) if values else None


def _mean_s(durations_ns: list[int]) -> float | None:
    # Sum in exact integer ns and divide once: no float error accumulates over many intervals.
    return sum(durations_ns) / (len(durations_ns) * _NS) if durations_ns else None
