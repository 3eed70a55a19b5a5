"""A small scripted lab run for test bags, independent of SPICE's simulator.

Six carriers join one after another at a shared start pose, get one of the
report's four products every 10 s when ready (report 4.4.2), visit one
workstation per step (lid, then fuses and/or drill, then back cover), queue
first come first served, are called in, processed for 5 s and leave through
the exit, as the state machines of report 3.3 do; now and then a carrier
gives up while enqueued (ERROR, the task is dropped). Both sides of every
exchange report it a few hundred ms apart, as separate processes do; every
message reaches the recorder a few ms after its stamp. Motion is straight
lines at 0.3 m/s between the start, a queue point, the entry, the centre and
the exit. All randomness comes from one seeded `numpy.random.Generator`.
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import partial
from typing import Any

import numpy as np

__all__ = ["STATIONS", "Record", "Script", "Segment", "script"]

_S = 1_000_000_000
_MS = 1_000_000
#: (id, RobotType.type, centre x, centre y)
STATIONS = (
    ("lid_cell", 3, 2.0, 6.0),
    ("fuses_cell", 2, 6.0, 6.0),
    ("drill_cell", 1, 6.0, 2.0),
    ("back_cover_cell", 0, 2.0, 2.0),
)
_VARIANTS = (
    ("lid_cell", "back_cover_cell"),
    ("lid_cell", "fuses_cell", "back_cover_cell"),
    ("lid_cell", "drill_cell", "back_cover_cell"),
    ("lid_cell", "fuses_cell", "drill_cell", "back_cover_cell"),
)
_START = (4.0, 4.0)
_SPEED = 0.3
#: (stamp ns, kind, fields): kind `state` (agent, type, old, old code, new, new code) or
#: `task` (carrier, task_state, task id, total_time).
Record = tuple[int, str, tuple[Any, ...]]


@dataclass(frozen=True, slots=True)
class Segment:
    """A carrier moving in a straight line from (x0, y0) at t0 to (x1, y1) at t1."""

    t0: int
    t1: int
    x0: float
    y0: float
    x1: float
    y1: float


@dataclass
class Script:
    """What happened: the records in stamp order, each carrier's motion, join times."""

    records: list[Record] = field(default_factory=list)
    motion: dict[str, list[Segment]] = field(default_factory=dict)
    joined: dict[str, int] = field(default_factory=dict)


@dataclass
class _Carrier:
    name: str
    state: str = "STARTUP"
    x: float = _START[0]
    y: float = _START[1]
    task: int = -1
    steps: list[str] = field(default_factory=list)
    started: int = 0
    queued: int = 0
    ready: bool = False
    epoch: int = 0  # bumps when a pending error must be forgotten


def script(carriers: int, duration_s: float, rng: np.random.Generator) -> Script:
    """Run the scripted lab for `duration_s` seconds with `carriers` carriers."""
    return _Lab(carriers, round(duration_s * _S), rng).run()


class _Lab:
    def __init__(self, n: int, end: int, rng: np.random.Generator) -> None:
        self.rng, self.end = rng, end
        self.out = Script()
        self.carriers = [_Carrier(f"polybot{3 + i:02d}") for i in range(n)]
        self.queue: dict[str, list[_Carrier]] = {s[0]: [] for s in STATIONS}
        self.busy: dict[str, bool] = dict.fromkeys(self.queue, False)
        self.heap: list[tuple[int, int, Callable[[int], None]]] = []
        self.seq = 0
        self.task_ids = 0
        self.variant = 0

    def at(self, t: int, action: Callable[[int], None]) -> None:
        self.seq += 1
        heapq.heappush(self.heap, (t, self.seq, action))

    def lag(self, low_ms: int = 20, high_ms: int = 300) -> int:
        return int(self.rng.integers(low_ms, high_ms)) * _MS

    def run(self) -> Script:
        for name, kind, _, _ in STATIONS:
            self.state(0, name, kind, "STARTUP", 3, "READY_FOR_ROBOT", 2)
        for i, c in enumerate(self.carriers):
            self.at((2 + 6 * i) * _S + self.lag(), partial(self.join, c=c))
        for k in range(1, self.end // (10 * _S) + 1):
            self.at(k * 10 * _S, self.allocate)
        while self.heap and self.heap[0][0] <= self.end:
            t, _, action = heapq.heappop(self.heap)
            action(t)
        self.out.records.sort(key=lambda r: r[0])
        return self.out

    # -- reports ---------------------------------------------------------------

    def state(self, t: int, agent: str, kind: int, old: str, oc: int, new: str, nc: int) -> None:
        self.out.records.append((t, "state", (agent, kind, old, oc, new, nc)))

    def move(self, t: int, c: _Carrier, x: float, y: float) -> int:
        """Drive `c` to (x, y) from `t`; returns the arrival time."""
        length = math.hypot(x - c.x, y - c.y)
        arrive = t + round((length / _SPEED) * _S * float(self.rng.uniform(1.0, 1.15))) + _MS
        self.out.motion.setdefault(c.name, []).append(Segment(t, arrive, c.x, c.y, x, y))
        c.x, c.y = x, y
        return arrive

    def carrier_to(self, t: int, c: _Carrier, new: str) -> None:
        codes = {"READY_FOR_JOB": 0, "STARTUP": 3, "ERROR": 4}
        old, c.state = c.state, new
        self.state(t, c.name, 5, old, codes.get(old, 1), new, codes.get(new, 1))

    def task(self, t: int, c: _Carrier, what: str, total: int) -> None:
        self.out.records.append((t, "task", (c.name, what, c.task % 256, total)))

    # -- the carriers' state machine -------------------------------------------

    def join(self, t: int, c: _Carrier) -> None:
        self.out.joined[c.name] = t
        self.out.motion[c.name] = [Segment(t, t, *_START, *_START)]
        self.at(t + _S + self.lag(), lambda t: self.carrier_to(t, c, "READY_FOR_JOB"))

    def allocate(self, t: int) -> None:
        for c in self.carriers:
            if c.state == "READY_FOR_JOB":
                c.task, self.task_ids = self.task_ids, self.task_ids + 1
                c.steps = list(_VARIANTS[self.variant % len(_VARIANTS)])
                self.variant += 1
                c.started = t
                self.task(t, c, "Task_start", 0)
                self.carrier_to(t + self.lag(5, 50), c, "FIND_WORKCELL")
                self.at(t + self.lag(100, 600), partial(self.find, c=c))

    def find(self, t: int, c: _Carrier) -> None:
        self.carrier_to(t, c, "MOVING")
        station = c.steps[0]
        sx, sy = _centre(station)
        slot = len(self.queue[station])
        qx, qy = sx - 0.75, sy - 0.6 + 0.6 * min(slot, 2)
        self.at(t + self.lag(200, 800), lambda t: self.register(t, c, station, qx, qy))

    def register(self, t: int, c: _Carrier, station: str, qx: float, qy: float) -> None:
        self.carrier_to(t, c, "REGISTER_WORK")
        t += self.lag(50, 200)
        self.carrier_to(t, c, "ENQUEUED")
        c.queued, c.ready, c.epoch = t, False, c.epoch + 1
        self.task(t + self.lag(1, 10), c, "Enqueue_start", 0)
        self.queue[station].append(c)
        arrive = self.move(t, c, qx, qy)
        self.at(arrive, lambda t: self.arrived_queue(t, c, station))
        if self.rng.random() < 0.08:  # this carrier will give up if still waiting then
            epoch = c.epoch
            self.at(t + int(self.rng.integers(15, 40)) * _S, lambda t: self.give_up(t, c, epoch))

    def arrived_queue(self, t: int, c: _Carrier, station: str) -> None:
        if c.state == "ENQUEUED":
            c.ready = True
            self.call(t, station)

    def give_up(self, t: int, c: _Carrier, epoch: int) -> None:
        if c.state != "ENQUEUED" or c.epoch != epoch:
            return
        for q in self.queue.values():
            if c in q:
                q.remove(c)
        self.carrier_to(t, c, "ERROR")
        self.task(t + self.lag(1, 10), c, "Error", 0)
        self.at(t + _S, lambda t: self.carrier_to(t, c, "READY_FOR_JOB"))

    def call(self, t: int, station: str) -> None:
        waiting = [c for c in self.queue[station] if c.ready]
        if self.busy[station] or not waiting:
            return
        c = waiting[0]
        self.queue[station].remove(c)
        self.busy[station] = True
        kind = _kind(station)
        self.state(t, station, kind, "READY_FOR_ROBOT", 2, "ROBOT_ENTERING", 1)
        t += self.lag()
        self.carrier_to(t, c, "ENTER_WORKCELL")
        self.task(t + self.lag(1, 10), c, "Enqueue_done", (t - c.queued) // _S)
        sx, sy = _centre(station)
        t = self.move(self.move(t, c, sx - 0.5, sy), c, sx, sy)
        self.carrier_to(t, c, "READY_FOR_PROCESS")
        self.at(t + self.lag(), lambda t: self.process(t, c, station))

    def process(self, t: int, c: _Carrier, station: str) -> None:
        kind = _kind(station)
        self.state(t, station, kind, "ROBOT_ENTERING", 1, f"PROCESSING {station[:-5]}", 1)
        t += 5 * _S
        self.state(t, station, kind, "PROCESSING", 1, "ROBOT_EXITING", 1)
        t += self.lag()
        self.carrier_to(t, c, "PROCESS_DONE")
        t += self.lag(50, 150)
        self.carrier_to(t, c, "EXIT_WORKCELL")
        sx, sy = _centre(station)
        arrive = self.move(t, c, sx + 0.5, sy)
        self.at(arrive, lambda t: self.exited(t, c, station))

    def exited(self, t: int, c: _Carrier, station: str) -> None:
        c.steps.pop(0)
        if c.steps:
            self.carrier_to(t, c, "FIND_WORKCELL")
            self.at(t + self.lag(100, 600), lambda t: self.find(t, c))
        else:
            self.carrier_to(t, c, "READY_FOR_JOB")
            self.task(t + self.lag(1, 10), c, "Task_done", (t - c.started) // _S)
        t += self.lag()
        extra = f" (queue {len(self.queue[station])})"
        self.state(t, station, _kind(station), "ROBOT_EXITING", 1, "READY_FOR_ROBOT" + extra, 2)
        self.busy[station] = False
        self.call(t, station)


def _centre(station: str) -> tuple[float, float]:
    return next((x, y) for name, _, x, y in STATIONS if name == station)


def _kind(station: str) -> int:
    return next(k for name, k, _, _ in STATIONS if name == station)
