"""Checking a control-scope replay in time segments, one per core.

A run's state at any time is the fold of its log up to then (what `spice
state` and `spice replan --from` rebuild), so the stretch of a run after a
time S can be checked from the fold of the events before S, without replaying
them: the first segment is replayed as usual while a forked worker per later
segment folds the events before its start and replays its stretch. Folding an
event costs a third to a half of checking it, and each process pays the
copy-on-write of the pages it touches, so on 2 cores a run is checked 2-15%
faster than in one sequence (bench/replay_speed.py). `log_segments` does
better for a clean log file: each process reads its own part of it.

Failures keep the sequential meaning exactly: if the first segment or any
worker finds a mismatch, the first segment's loop (a live replay, not a fold)
goes on through the rest of the run and reports the first divergence as a
sequential replay would, at the same event. Only the control scope is split:
re-simulating needs the simulator's noise state, which the log does not hold.
"""

from __future__ import annotations

import multiprocessing
import os
import sys
import threading
from bisect import bisect_left
from collections.abc import Sequence
from dataclasses import dataclass
from multiprocessing.connection import Connection
from typing import Any

from spice.events import Event, RunEnded
from spice.runtime.replay import (
    _T_NS,
    Recording,
    _Checker,
    _End,
    continue_as,
    system,
)

__all__ = ["FOLD_COST", "Segment", "balanced", "can_fork", "check_in_segments", "segments_of"]

#: The cost of folding an event relative to checking it: 0.3 for 5 carriers, up to 0.6 for
#: 50, where Poses (as cheap to fold as to check) are most of the events.
FOLD_COST = 0.3


@dataclass(frozen=True)
class Segment:
    """A stretch of a run: events [start, stop) of the log, run time [start_ns, stop_ns)."""

    start: int
    stop: int
    start_ns: int
    stop_ns: int


def can_fork() -> bool:
    """Whether workers can be forked here (Linux, and no other threads to break by forking)."""
    return sys.platform == "linux" and threading.active_count() == 1


def segments_of(events: Sequence[Event], jobs: int, period_ns: int, end_ns: int) -> list[Segment]:
    """Split a run into `jobs` stretches that take about as long to check, each on its own core.

    A later segment also folds every event before it, so segments get
    shorter towards the end of the run. Cuts fall on control periods; a
    segment that would be empty is left out.
    """
    # In memory: a later segment folds the events before it and checks its own.
    cuts = [int(k) for k in balanced(len(events), jobs, FOLD_COST, 1.0)]
    bounds = [0]
    starts = [0]
    for k in cuts:
        if not 0 < k < len(events):
            continue
        at_ns = -(-events[k].t_ns // period_ns) * period_ns
        index = bisect_left(events, at_ns, key=_T_NS)
        if index > starts[-1] and at_ns < end_ns:
            starts.append(index)
            bounds.append(at_ns)
    bounds.append(end_ns)
    stops = [*starts[1:], len(events)]
    return [Segment(starts[i], stops[i], bounds[i], bounds[i + 1]) for i in range(len(starts))]


def balanced(total: float, jobs: int, history: float, own: float) -> list[float]:
    """Cuts of `total` events (or bytes) into `jobs` segments of equal cost.

    Segment i costs `history` * k_i (what it pays for the events before it)
    plus `own` * (k_{i+1} - k_i) (for its own events); with a cost c per
    segment, k_{i+1} = k_i + (c - history * k_i) / own, and c is found by
    bisection so that the last segment ends at `total`.
    """
    if jobs <= 1 or total == 0:
        return []

    def ends(c: float) -> list[float]:
        k, out = 0.0, []
        for _ in range(jobs):
            k += max(c - history * k, 0.0) / own
            out.append(k)
        return out

    low, high = 0.0, float(total) * own
    for _ in range(60):
        mid = (low + high) / 2
        if ends(mid)[-1] < total:
            low = mid
        else:
            high = mid
    return ends(high)[:-1]


def check_in_segments(
    recording: Recording,
    inputs: Sequence[Event],
    plant: Sequence[Event],
    segments: Sequence[Segment],
    check: _Checker,
) -> None:
    """Check every event of a recording, the segments after the first in forked workers.

    On return `check.index` is the number of events checked; a Divergence
    propagates from the point a sequential replay would report it.
    """
    events = recording.events
    ended = events[-1] if isinstance(events[-1], RunEnded) else None
    context = multiprocessing.get_context("fork")
    workers: list[tuple[Any, Connection]] = []
    for segment in segments[1:]:
        receive, send = context.Pipe(duplex=False)
        worker = context.Process(
            target=_worker,
            args=(send, recording, inputs, plant, segment, segment is segments[-1], ended),
            daemon=True,
        )
        worker.start()
        send.close()
        workers.append((worker, receive))
    try:
        first = segments[0]
        # Built after forking, here and in each worker at once.
        loop = system(recording.config, inputs, check, plant=plant)
        try:
            loop.emit([recording.header])
            loop.run(lambda: first.stop_ns)
            if len(segments) == 1:
                if ended is not None:
                    loop.emit([ended])
                return
            passed = check.index == first.stop and all(_passed(r) for _, r in workers)
        except _End:
            return
        if passed:
            check.index = len(events)
            return
        try:
            # The sequential replay from here finds the first divergence.
            loop.run(lambda: segments[-1].stop_ns)
            if ended is not None:
                loop.emit([ended])
        except _End:
            pass
    finally:
        for worker, receive in workers:
            receive.close()
            worker.kill()
            worker.join()


def _passed(receive: Connection) -> bool:
    try:
        return bool(receive.recv())
    except EOFError:  # the worker died without answering
        return False


def _worker(
    send: Connection,
    recording: Recording,
    inputs: Sequence[Event],
    plant: Sequence[Event],
    segment: Segment,
    last: bool,
    ended: Event | None,
) -> None:
    """In a forked worker: fold the events before the segment, then check its events."""
    passed = False
    try:
        events = recording.events
        check = _Checker(events)
        check.index = segment.start
        history = events[: segment.start]
        loop = continue_as(recording.config, history, inputs, check, plant=plant)
        try:
            loop.run(lambda: segment.stop_ns)
            if last and ended is not None:
                loop.emit([ended])
        except _End:
            pass
        passed = check.index == segment.stop
    except BaseException:
        passed = False
    finally:
        send.send(passed)
        send.close()
        os._exit(0)
