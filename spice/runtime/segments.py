"""A control-scope replay in time segments, each process reading and checking its own.

A run's state at any time is the fold of its log up to then, so the stretch
of a run after a time S can be checked from the fold of the events before S
without replaying them. A `Segmenter` chooses the cuts; `check_in_segments`
forks a worker per segment after the first, before anything is decoded: the
parent reads the events before the first cut and checks them, while each
worker folds the history before its segment (the log less the poses a later
pose overwrites, `spice.runtime.history`), then reads and checks its own.

The parent takes the decision digest over its segment and goes on with the
bytes each worker sends of its own, in order; the counts add up the same way.
Anything but a clean pass (a mismatch anywhere, a worker that dies, a log the
reader refuses) returns None, and the caller replays the log in one
sequence: a divergence is always reported as a sequential replay reports it.
Only the control scope is split: re-simulating needs the simulator's noise
state at the cut, which the log does not hold.
"""

from __future__ import annotations

import hashlib
import multiprocessing
import os
import sys
import threading
from collections.abc import Sequence
from dataclasses import dataclass
from multiprocessing.connection import Connection
from pathlib import Path
from typing import Any, Protocol

from spice.events import Event, RunEnded
from spice.kernel.config import RunConfig
from spice.kernel.fold import Projection
from spice.kernel.loop import Loop
from spice.log import LogReader
from spice.runtime.assemble import System
from spice.runtime.checking import Checker, End, ReplayResult, fed_events
from spice.runtime.feeds import InputFeed, PlantFeed
from spice.runtime.history import history_before
from spice.runtime.recording import check_readable, decision_bytes, load_recording
from spice.runtime.resume import replay_system, resume

__all__ = [
    "HISTORY_COST",
    "LOAD_COST",
    "MIN_BYTES",
    "ByChunks",
    "Segmenter",
    "balanced",
    "can_fork",
    "check_in_segments",
    "cuts_of",
]

#: The cost of reading and decoding an event relative to checking it (0.6 for 5
#: carriers, 0.9 for 50, bench/replay_speed.py).
LOAD_COST = 0.75
#: The cost, for a worker, of an event before its segment (read without the
#: spent poses, folded) relative to checking one.
HISTORY_COST = 0.45

_Part = tuple[int, int, bytes, bool]
"""A worker's findings on its segment: events, decisions, their digest bytes, run ended."""


class Segmenter(Protocol):
    """Where to cut a log for a replay in segments: run times, on control periods."""

    def cuts(self, log: LogReader, period_ns: int) -> list[int]:
        """Strictly increasing run times inside the log; none: check it in one sequence."""
        ...


#: The chunk data below which a replay in segments does not pay on 2 cores: forking and
#: folding each worker's history cost more than they save (bench/RESULTS.md, issue 15:
#: 5% slower at 5 carriers, 6.7 MB; even at 12, 15.7 MB; 45% faster at 50).
MIN_BYTES = 16 << 20


@dataclass(frozen=True)
class ByChunks:
    """`jobs` segments of about equal cost, from the sizes of the log's chunks.

    A log with less than `min_bytes` of (uncompressed) chunk data is not cut.
    """

    jobs: int
    min_bytes: int = MIN_BYTES

    def cuts(self, log: LogReader, period_ns: int) -> list[int]:
        """Cuts from the chunk index (a clean log's), before anything is decoded."""
        spans = log.chunk_spans()
        if sum(size for _, _, size in spans) < self.min_bytes:
            return []
        return cuts_of(spans, self.jobs, period_ns)


def can_fork() -> bool:
    """Whether workers can be forked here (Linux, and no other threads to break by forking)."""
    return sys.platform == "linux" and threading.active_count() == 1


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


def cuts_of(spans: list[tuple[int, int, int]], jobs: int, period_ns: int) -> list[int]:
    """Run times that cut a log into `jobs` segments of equal cost, from its chunks' sizes.

    `spans` is `LogReader.chunk_spans()`; bytes stand in for events. Cuts
    fall on control periods, strictly increasing; fewer when chunks are few.
    """
    total = sum(size for _, _, size in spans)
    cuts: list[int] = []
    # Each segment pays for its history and reads and checks its own events.
    for k in balanced(total, jobs, HISTORY_COST, 1 + LOAD_COST):
        seen = 0
        for start_ns, end_ns, size in spans:
            if seen + size >= k:
                at_ns = start_ns + round((k - seen) / max(size, 1) * (end_ns - start_ns))
                break
            seen += size
        else:
            continue
        at_ns = -(-at_ns // period_ns) * period_ns
        if at_ns > (cuts[-1] if cuts else 0) and at_ns <= spans[-1][1]:
            cuts.append(at_ns)
    return cuts


def check_in_segments(path: Path, config: RunConfig, cuts: Sequence[int]) -> ReplayResult | None:
    """Check a clean log's control decisions in a process per segment, each reading its part.

    None when it did not pass (then replay it in one sequence to find where).
    """
    # Built once, before forking, not in each process at once; each fills the feeds.
    system = replay_system(config, (), ())
    bounds: list[int | None] = [0, *cuts, None]
    context = multiprocessing.get_context("fork")
    workers: list[tuple[Any, Connection]] = []
    try:
        for i in range(1, len(bounds) - 1):
            receive, send = context.Pipe(duplex=False)
            start_ns = bounds[i]
            assert start_ns is not None
            worker = context.Process(
                target=_worker, args=(send, path, system, start_ns, bounds[i + 1]), daemon=True
            )
            worker.start()
            send.close()
            workers.append((worker, receive))
        hasher = hashlib.sha256()
        head = _check_first(path, system, cuts[0], hasher)
        if head is None:
            return None
        events, decisions = head
        ended = False
        for _, receive in workers:
            part = _answer(receive)
            if part is None:
                return None
            count, made, digest_bytes, ended = part
            events += count
            decisions += made
            hasher.update(digest_bytes)
        return ReplayResult(
            events, decisions, hasher.hexdigest(), ended, "control", len(bounds) - 1
        )
    finally:
        for worker, receive in workers:
            receive.close()
            worker.kill()
            worker.join()


def _fill(system: System, inputs: Sequence[Event], plant: Sequence[Event]) -> None:
    """Put feeds of `inputs` and `plant` in the prebuilt system's feeds' places."""
    system.replace(system.operator, InputFeed(inputs))
    system.replace(system.plant, PlantFeed(plant))


def _check_first(
    path: Path, system: System, stop_ns: int, hasher: hashlib._Hash
) -> tuple[int, int] | None:
    """Check the events before `stop_ns` from the start, hashing its decisions into
    `hasher`: (events, decisions), or None if they fail."""
    try:
        recording = load_recording(path, until_ns=stop_ns, hasher=hasher)
        if recording.config != system.config:  # the header and the metadata disagree
            return None
        inputs, plant = fed_events(recording.events[1:], recording.inputs, True)
        assert plant is not None
        _fill(system, inputs, plant)
        check = Checker(recording.events)
        loop = Loop(system.components, check.check, period_ns=system.config.period_ms * 10**6)
        loop.emit([recording.header])
        loop.run(lambda: stop_ns)
    except End:  # more events re-derived than recorded before the cut
        return None
    except Exception:
        return None
    if check.index != len(recording.events):
        return None
    return check.index, recording.decisions


def _answer(receive: Connection) -> _Part | None:
    """A worker's findings, or None if it did not pass (or died without answering)."""
    try:
        passed, part = receive.recv()
    except EOFError:
        return None
    return part if passed else None


def _worker(
    send: Connection, path: Path, system: System, start_ns: int, stop_ns: int | None
) -> None:
    """In a forked worker: fold the history before the segment, read the segment, check it."""
    passed, part = False, None
    try:
        with LogReader(path) as log:
            inputs = log.run_metadata().source_inputs
            history = history_before(log, start_ns, Projection(system.components))
            events, digest_bytes, decisions = _read_segment(log, inputs, start_ns, stop_ns)
        fed, plant = fed_events(events, inputs, True)
        assert plant is not None
        _fill(system, fed, plant)
        check = Checker(events)
        loop = resume(system, history, check.check)
        ended = events[-1] if events and isinstance(events[-1], RunEnded) else None
        last = stop_ns is None
        end_ns = stop_ns
        if end_ns is None:
            end_ns = events[-1].t_ns + 1 if ended is None else ended.t_ns
        exhausted = False
        try:
            loop.run(lambda: end_ns)
            if last and ended is not None:
                loop.emit([ended])
        except End:  # the log is exhausted: the end of the run, or a failure mid-log
            exhausted = True
        passed = bool(events) and check.index == len(events) and (last or not exhausted)
        part = (len(events), decisions, digest_bytes, ended is not None)
    except BaseException:
        passed = False
    finally:
        send.send((passed, part))
        send.close()
        os._exit(0)


def _read_segment(
    log: LogReader, inputs: frozenset[str], start_ns: int, stop_ns: int | None
) -> tuple[list[Event], bytes, int]:
    """The events in [start_ns, stop_ns), their decisions' digest bytes and how many."""
    events: list[Event] = []
    parts: list[bytes] = []
    topics: dict[type[Event], bytes] = {}
    for batch, payloads in log.event_batches(start_ns=start_ns, end_ns=stop_ns):
        events += batch
        parts += decision_bytes(batch, payloads, inputs, topics)
    check_readable(log.path, log.report)  # a failed worker: one sequence reports them
    return events, b"".join(parts), len(parts) // 2
