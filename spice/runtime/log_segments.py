"""A control-scope replay in segments where each process reads its own part of the log.

`segments` forks its workers after the whole log is read, so reading (a third
of a 5-carrier replay) stays on one core. Here the cuts come from the log's
chunk index, before anything is decoded: the parent forks at once, reads the
events before the first cut and checks them, while each worker reads and
checks its own segment, after folding the history before it: the log less
the poses a later pose overwrites (`history`), so a worker decodes little
of what comes before its start.

The parent takes the decision digest over its segment and goes on with the
bytes each worker sends of its own, in order; the counts add up the same way.

Anything but a clean pass (a mismatch anywhere, a worker that dies, a log the
reader refuses) returns None, and the caller replays the log in one sequence:
a divergence is always reported as a sequential replay reports it.
"""

from __future__ import annotations

import hashlib
import json
import multiprocessing
import os
from multiprocessing.connection import Connection
from pathlib import Path
from typing import Any

from spice.errors import SpiceError
from spice.events import Event, RunEnded
from spice.log import LogReader
from spice.runtime.component import Component
from spice.runtime.config import RunConfig
from spice.runtime.history import history_before
from spice.runtime.recording import (
    check_readable,
    decision_bytes,
    input_sources,
    load_recording,
)
from spice.runtime.replay import (
    ReplayResult,
    _Checker,
    _End,
    _fed,
    _fed_events,
    continue_as,
    prebuilt,
    replay,
    system,
)
from spice.runtime.segments import balanced, can_fork

__all__ = ["HISTORY_COST", "LOAD_COST", "cuts_of", "replay_log_in_segments", "replay_path"]

#: The cost of reading and decoding an event relative to checking it (0.6 for 5
#: carriers, 0.9 for 50, bench/replay_speed.py).
LOAD_COST = 0.75
#: The cost, for a worker, of an event before its segment (read without the
#: spent poses, folded) relative to checking one.
HISTORY_COST = 0.45

_Part = tuple[int, int, bytes, bool]
"""A worker's findings on its segment: events, decisions, their digest bytes, run ended."""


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


def replay_path(path: str | os.PathLike[str], scope: str = "all", *, jobs: int = 1) -> ReplayResult:
    """Replay the log at `path` (what `spice replay` does): in segments read by each
    process where that applies, else read whole and replayed by `replay`."""
    if scope == "control" and jobs > 1:
        result = replay_log_in_segments(Path(path), jobs)
        if result is not None:
            return result
    return replay(load_recording(path), scope, jobs=jobs)


def replay_log_in_segments(path: Path, jobs: int) -> ReplayResult | None:
    """Check a clean log's control decisions in `jobs` processes, each reading its part.

    None when this way does not apply (a crashed or forked run, no fork here,
    too few chunks) or did not pass: then replay it in one sequence.
    """
    if not can_fork():
        return None
    with LogReader(path) as log:
        run = log.metadata().get("spice.run", {})
        spans = log.chunk_spans()
    if not spans or "fork_ns" in run or "config" not in run:
        return None
    try:
        config = RunConfig(**json.loads(run["config"]))
    except (TypeError, ValueError):
        return None
    cuts = cuts_of(spans, jobs, config.period_ms * 1_000_000)
    if not cuts:
        return None
    try:
        components = prebuilt(config)  # once, before forking, not in each process at once
    except SpiceError:
        return None
    bounds = [0, *cuts, None]
    context = multiprocessing.get_context("fork")
    workers: list[tuple[Any, Connection]] = []
    try:
        for i in range(1, len(bounds) - 1):
            receive, send = context.Pipe(duplex=False)
            worker = context.Process(
                target=_worker,
                args=(send, path, config, components, bounds[i], bounds[i + 1]),
                daemon=True,
            )
            worker.start()
            send.close()
            workers.append((worker, receive))
        hasher = hashlib.sha256()
        head = _check_first(path, config, components, cuts[0], hasher)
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


def _check_first(
    path: Path,
    config: RunConfig,
    components: list[Component],
    stop_ns: int,
    hasher: hashlib._Hash,
) -> tuple[int, int] | None:
    """Check the events before `stop_ns` from the start, hashing its decisions into
    `hasher`: (events, decisions), or None if they fail."""
    try:
        recording = load_recording(path, until_ns=stop_ns, hasher=hasher)
        if recording.config != config:  # the header and the metadata disagree
            return None
        inputs, plant = _fed(recording, True)
        check = _Checker(recording.events)
        loop = system(config, inputs, check, plant=plant, components=components)
        loop.emit([recording.header])
        loop.run(lambda: stop_ns)
    except _End:  # more events re-derived than recorded before the cut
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
    send: Connection,
    path: Path,
    config: RunConfig,
    components: list[Component],
    start_ns: int,
    stop_ns: int | None,
) -> None:
    """In a forked worker: fold the history before the segment, read the segment, check it."""
    passed, part = False, None
    try:
        with LogReader(path) as log:
            inputs = input_sources(log.metadata())
            history = history_before(log, start_ns)
            events, digest_bytes, decisions = _read_segment(log, inputs, start_ns, stop_ns)
        fed, plant = _fed_events(events, inputs, True)
        check = _Checker(events)
        loop = continue_as(config, history, fed, check, plant=plant, components=components)
        ended = events[-1] if events and isinstance(events[-1], RunEnded) else None
        last = stop_ns is None
        if stop_ns is None:
            stop_ns = events[-1].t_ns + 1 if ended is None else ended.t_ns
        end_ns = stop_ns
        exhausted = False
        try:
            loop.run(lambda: end_ns)
            if last and ended is not None:
                loop.emit([ended])
        except _End:  # the log is exhausted: the end of the run, or a failure mid-log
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
