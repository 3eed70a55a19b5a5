"""Invariants every run must keep, checked over its log: for tests, campaigns and `spice check`.

Written apart from the components they judge, as plainly as possible (an
independent oracle, like `spice.traffic.validate`):

- **tasks**: every task is assigned once, to a carrier without another open
  task, and ends at most once (completed or aborted) by the carrier that has
  it; assigned = completed + aborted + still open at the end.
- **queue points**: a workstation's queue point is held by at most one
  carrier at a time, a carrier holds at most one point, and only the holder
  releases it.
- **motion**: no carrier moves between two of the plant's poses further than
  the PolyBot's top speed allows in the time between them (plus the slip and
  a millimetre); the operator's lifts (a `moved_clear` fault and its pose) are
  the one jump allowed, and the plant's next pose may be a period's drive from
  where the lift put it (the plant moves last in the period).
- **plans**: stepped plans (STAP's) are conflict-free on the run's STAP cells:
  no two carriers in one cell, swapping cells or following into a cell just
  left, no plan on a blocked cell (`spice.traffic.validate.conflicts`).
"""

from __future__ import annotations

import contextlib
import json
import math
import os
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Literal

from spice.errors import SpiceError
from spice.events import (
    Event,
    FaultInjected,
    PlanEmitted,
    Pose,
    QueueAssigned,
    QueueReleased,
    RunStarted,
    TaskAborted,
    TaskAssigned,
    TaskCompleted,
)
from spice.kernel.strategies import plan_kinds
from spice.log import LogReader
from spice.scenario import load_scenario
from spice.sim.kinematics import POLYBOT, Limits
from spice.traffic import conflicts
from spice.traffic.model import Plan
from spice.traffic.stap import StapLayout, stap_layout

__all__ = ["INVARIANTS", "TOPICS", "Invariant", "Violation", "check_events", "check_log"]

Invariant = Literal["tasks", "queue points", "motion", "plans"]
INVARIANTS: tuple[Invariant, ...] = ("tasks", "queue points", "motion", "plans")

#: What the checks read of a log.
TOPICS = tuple(
    t.topic
    for t in (
        RunStarted,
        TaskAssigned,
        TaskCompleted,
        TaskAborted,
        QueueAssigned,
        QueueReleased,
        Pose,
        FaultInjected,
        PlanEmitted,
    )
)

#: Relative slack on the top speed: the actuation slip is 2% of v (spice.fleets.simulator).
_SLIP = 1.1
_MM = 0.001
_PLANT = "sim"


@dataclass(frozen=True)
class Violation:
    """One broken invariant, at a time of the run."""

    invariant: Invariant
    t_ns: int
    detail: str

    def __str__(self) -> str:
        return f"{self.invariant} at t={self.t_ns / 1e9:.3f} s: {self.detail}"


def check_log(path: str | os.PathLike[str]) -> list[Violation]:
    """Every violation in the log at `path`, in time order; LogError if it cannot be read."""
    with LogReader(path) as log:
        events = list(log.events(list(TOPICS)))
    header = next((e for e in events if isinstance(e, RunStarted)), None)
    period_ns = 100_000_000  # a config without a period (an old or foreign log): the default
    if header is not None:
        with contextlib.suppress(KeyError, ValueError, TypeError):
            period_ns = int(json.loads(header.config)["period_ms"]) * 1_000_000
    return check_events(events, layout=_layout(events), period_ns=period_ns)


def _layout(events: list[Event]) -> StapLayout | None:
    """The STAP cells of the run's scenario, where it has stepped plans to check."""
    kinds = plan_kinds()
    if not any(isinstance(e, PlanEmitted) and kinds.get(e.planner) == "steps" for e in events):
        return None
    header = next((e for e in events if isinstance(e, RunStarted)), None)
    if header is None:
        return None
    try:
        return stap_layout(load_scenario(json.loads(header.config)["scenario"]))
    except (SpiceError, KeyError, ValueError, TypeError):
        return None  # no floor to check the plans on: the other invariants still hold


def check_events(
    events: Iterable[Event],
    *,
    layout: StapLayout | None = None,
    limits: Limits = POLYBOT,
    period_ns: int = 100_000_000,
) -> list[Violation]:
    """Every violation among `events` (in log order); stepped plans only with a `layout`."""
    tasks, queues, motion = _Tasks(), _Queues(), _Motion(limits, period_ns)
    plans: list[Plan] = []
    kinds = plan_kinds()
    for e in events:
        if isinstance(e, TaskAssigned | TaskCompleted | TaskAborted):
            tasks.see(e)
        elif isinstance(e, QueueAssigned | QueueReleased):
            queues.see(e)
        elif isinstance(e, Pose | FaultInjected):
            motion.see(e)
        elif isinstance(e, PlanEmitted) and layout is not None and kinds.get(e.planner) == "steps":
            cells = tuple(layout.cell_of(w.x, w.y) for w in e.waypoints)
            plans.append(Plan(agent=e.carrier, t0=e.start_step, cells=cells))
    found = tasks.violations + queues.violations + motion.violations
    if layout is not None and plans:
        for c in conflicts(plans, blocked=layout.token_grid.blocked):
            detail = f"{c.kind} of {', '.join(c.agents)} at cell {c.cell}, STAP step {c.time}"
            found.append(Violation("plans", 0, detail))
    return sorted(found, key=lambda v: (v.t_ns, INVARIANTS.index(v.invariant)))


class _Tasks:
    def __init__(self) -> None:
        self.open: dict[str, TaskAssigned] = {}
        self.seen: set[int] = set()
        self.redo: set[int] = set()
        """Tasks aborted, which may be assigned once more (a live run hands them on)."""
        self.violations: list[Violation] = []

    def see(self, e: TaskAssigned | TaskCompleted | TaskAborted) -> None:
        held = self.open.get(e.carrier)
        if isinstance(e, TaskAssigned):
            if e.task_id in self.redo:
                self.redo.discard(e.task_id)
            elif e.task_id in self.seen:
                self._bad(e, f"task {e.task_id} assigned again, to {e.carrier}")
            if held is not None:
                self._bad(e, f"{e.carrier} given task {e.task_id} with task {held.task_id} open")
            self.seen.add(e.task_id)
            self.open[e.carrier] = e
            return
        ended = "completed" if isinstance(e, TaskCompleted) else "aborted"
        if held is None or held.task_id != e.task_id:
            holds = "no task" if held is None else f"task {held.task_id}"
            self._bad(e, f"task {e.task_id} {ended} by {e.carrier}, which holds {holds}")
            return
        if held.variant != e.variant:
            self._bad(e, f"task {e.task_id} {ended} as {e.variant!r}, assigned {held.variant!r}")
        if isinstance(e, TaskAborted):
            self.redo.add(e.task_id)
        del self.open[e.carrier]

    def _bad(self, e: Event, detail: str) -> None:
        self.violations.append(Violation("tasks", e.t_ns, detail))


class _Queues:
    def __init__(self) -> None:
        self.holder: dict[tuple[str, int], str] = {}
        self.held: dict[str, tuple[str, int]] = {}
        self.violations: list[Violation] = []

    def see(self, e: QueueAssigned | QueueReleased) -> None:
        point = (e.workstation, e.slot)
        where = f"{e.workstation} slot {e.slot}"
        holder = self.holder.get(point)
        if isinstance(e, QueueAssigned):
            if holder is not None:
                self._bad(e, f"{where} given to {e.carrier} while {holder} holds it")
            other = self.held.get(e.carrier)
            if other is not None:
                self._bad(e, f"{e.carrier} given {where} while it holds {other[0]} slot {other[1]}")
            self.holder[point], self.held[e.carrier] = e.carrier, point
            return
        if holder != e.carrier:
            self._bad(e, f"{where} released for {e.carrier}, held by {holder or 'nobody'}")
            return
        del self.holder[point]
        self.held.pop(e.carrier, None)

    def _bad(self, e: Event, detail: str) -> None:
        self.violations.append(Violation("queue points", e.t_ns, detail))


class _Motion:
    def __init__(self, limits: Limits, period_ns: int) -> None:
        self.v_max = limits.v_max * _SLIP
        self.period_ns = period_ns
        self.last: dict[str, Pose] = {}
        self.lifted: set[str] = set()
        self.violations: list[Violation] = []

    def see(self, e: Pose | FaultInjected) -> None:
        if isinstance(e, FaultInjected):
            if e.kind == "moved_clear":
                self.lifted.add(e.target)
            return
        if e.source != _PLANT:  # the operator's lift: where the carrier is put
            if e.carrier in self.lifted:
                self.lifted.discard(e.carrier)
                self.last[e.carrier] = e
            return
        before = self.last.get(e.carrier)
        self.last[e.carrier] = e
        if before is None:
            return
        moved = math.hypot(e.x - before.x, e.y - before.y)
        allowed = self.v_max * max(e.t_ns - before.t_ns, self.period_ns) / 1e9 + _MM
        if moved > allowed:
            self.violations.append(
                Violation(
                    "motion",
                    e.t_ns,
                    f"{e.carrier} moved {moved:.3f} m in {(e.t_ns - before.t_ns) / 1e9:.3f} s "
                    f"(at most {allowed:.3f} m)",
                )
            )
