"""A control-scope replay in segments where each process reads its own part of the log.

`segments` forks its workers after the whole log is read, so reading (a third
of a 5-carrier replay) stays on one core. Here the cuts come from the log's
chunk index, before anything is decoded: the parent forks at once, reads the
events before the first cut and checks them, while each worker reads the
events up to its segment's end, folds those before its start and checks the
rest. The last worker reads the whole log, so it also gives the digest, the
decision count and whether the run ended.

Anything but a clean pass (a mismatch anywhere, a worker that dies, a log the
reader refuses) returns None, and the caller replays the log in one sequence:
a divergence is always reported as a sequential replay reports it.
"""

from __future__ import annotations

import json
import multiprocessing
import os
from bisect import bisect_left
from multiprocessing.connection import Connection
from pathlib import Path
from typing import Any

from spice.events import RunEnded
from spice.log import LogReader
from spice.runtime.config import RunConfig
from spice.runtime.recording import load_recording
from spice.runtime.replay import (
    _T_NS,
    ReplayResult,
    _Checker,
    _End,
    _fed,
    continue_as,
    replay,
    system,
)
from spice.runtime.segments import _balanced, can_fork

__all__ = ["LOAD_COST", "cuts_of", "replay_log_in_segments", "replay_path"]

#: The cost of reading and decoding an event relative to checking it (0.6 for 5
#: carriers, 0.9 for 50, bench/replay_speed.py).
LOAD_COST = 0.75

_Summary = tuple[int, int, str, bool, list[int]]
"""The last worker's findings: events, decisions, digest, ended, the cut indices."""


def cuts_of(spans: list[tuple[int, int, int]], jobs: int, period_ns: int) -> list[int]:
    """Run times that cut a log into `jobs` segments of equal cost, from its chunks' sizes.

    `spans` is `LogReader.chunk_spans()`; bytes stand in for events. Cuts
    fall on control periods, strictly increasing; fewer when chunks are few.
    """
    total = sum(size for _, _, size in spans)
    cuts: list[int] = []
    for k in _balanced(total, jobs, LOAD_COST):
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
        period_ns = RunConfig(**json.loads(run["config"])).period_ms * 1_000_000
    except (TypeError, ValueError):
        return None
    cuts = cuts_of(spans, jobs, period_ns)
    if not cuts:
        return None
    bounds = [0, *cuts, None]
    context = multiprocessing.get_context("fork")
    workers: list[tuple[Any, Connection]] = []
    try:
        for i in range(1, len(bounds) - 1):
            receive, send = context.Pipe(duplex=False)
            worker = context.Process(
                target=_worker, args=(send, path, bounds[i], bounds[i + 1], cuts), daemon=True
            )
            worker.start()
            send.close()
            workers.append((worker, receive))
        head = _check_first(path, cuts[0])
        if head is None:
            return None
        answers = [_answer(receive) for _, receive in workers]
        if not all(passed for passed, _ in answers):
            return None
        summary = answers[-1][1]
        if summary is None or summary[4][0] != head:
            return None
        events, decisions, digest, ended, _ = summary
        return ReplayResult(events, decisions, digest, ended, "control", len(bounds) - 1)
    finally:
        for worker, receive in workers:
            receive.close()
            worker.kill()
            worker.join()


def _check_first(path: Path, stop_ns: int) -> int | None:
    """Check the events before `stop_ns` from the start; how many, or None if they fail."""
    try:
        recording = load_recording(path, until_ns=stop_ns)
        inputs, plant = _fed(recording, True)
        check = _Checker(recording.events)
        loop = system(recording.config, inputs, check, plant=plant)
        loop.emit([recording.header])
        loop.run(lambda: stop_ns)
    except _End:  # more events re-derived than recorded before the cut
        return None
    except Exception:
        return None
    return check.index if check.index == len(recording.events) else None


def _answer(receive: Connection) -> tuple[bool, _Summary | None]:
    try:
        passed, summary = receive.recv()
        return bool(passed), summary
    except EOFError:  # the worker died without answering
        return False, None


def _worker(
    send: Connection, path: Path, start_ns: int, stop_ns: int | None, cuts: list[int]
) -> None:
    """In a forked worker: read up to the segment's end, fold before its start, check it."""
    passed, summary = False, None
    try:
        recording = load_recording(path, until_ns=stop_ns)
        events = recording.events
        start = bisect_left(events, start_ns, key=_T_NS)
        inputs, plant = _fed(recording, True)
        check = _Checker(events)
        check.index = start
        loop = continue_as(recording.config, events[:start], inputs, check, plant=plant)
        ended = events[-1] if isinstance(events[-1], RunEnded) else None
        last = stop_ns is None
        if stop_ns is None:
            stop_ns = events[-1].t_ns + 1 if ended is None else ended.t_ns
        end_ns = stop_ns
        try:
            loop.run(lambda: end_ns)
            if last and ended is not None:
                loop.emit([ended])
        except _End:  # the log is exhausted: the end of the run, or a failure mid-log
            passed = last and check.index == len(events)
        else:
            passed = check.index == len(events)
        if last:
            found = [bisect_left(events, at, key=_T_NS) for at in cuts]
            summary = (len(events), recording.decisions, recording.digest, ended is not None, found)
    except BaseException:
        passed = False
    finally:
        send.send((passed, summary))
        send.close()
        os._exit(0)
