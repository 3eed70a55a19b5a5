"""Replay a recorded run: feed its inputs through fresh components and check every decision.

`replay(log, scope)` rebuilds the run's system with the recorded inputs in
the operator's place (`spice.runtime.resume.replay_system`) and checks every
event it emits against the recorded one (`spice.runtime.checking`), stopping
at the first divergence. With scope `control` the plant (the simulator) is
taken as recorded, as a real robot's poses would be: its events are fed in
its place in the tick order, and every decision of the control system (swarm
manager, allocators, workstations, carriers' state machines, planners,
queues) is re-derived and checked against that recorded world. It checks
less (not the simulator's own physics) and runs several times faster, since
simulating is most of a run's work.

A live run (`spice run --fleet ros2`, origin `live`) is checked in scope
`control` whatever is asked: the robots were its plant, their poses its logged
inputs (`spice.robots.inputs`), and every decision is re-derived from them.

A forked run (`spice replan --from T`) is replayed as it was made: its
parent's configuration up to the fork, its own from there on.

One driver; how a log is split is its `segmenter`'s choice. With one
(`ByChunks(jobs)`) a clean control-scope log is checked in time segments,
a process each (`spice.runtime.segments`); anything else, and any segmented
check that does not pass, is replayed here in one sequence, so a divergence
is reported at the same event either way.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

from spice.errors import SpiceError, UsageError
from spice.events import Event, RunEnded
from spice.kernel.choices import SCOPES, ReplayScope
from spice.kernel.config import RunConfig
from spice.kernel.loop import Loop
from spice.log import LogReader
from spice.runtime.checking import Checker, Divergence, End, ReplayResult, fed_events
from spice.runtime.real_fork import fork_loop, logged_fork
from spice.runtime.recording import Recording, load_recording
from spice.runtime.resume import later, replay_system, resume
from spice.runtime.segments import Segmenter, can_fork, check_in_segments

__all__ = ["Divergence", "ReplayResult", "replay"]


def replay(
    log: Recording | str | os.PathLike[str],
    scope: ReplayScope = "all",
    *,
    segmenter: Segmenter | None = None,
) -> ReplayResult:
    """Re-derive every decision of a recorded run from its inputs; Divergence at the first
    mismatch. `log` is a log's path or a recording read already."""
    if scope not in SCOPES:
        raise SpiceError(f"replay scope {scope!r}: expected one of {', '.join(SCOPES)}")
    path = log.path if isinstance(log, Recording) else Path(log)
    with LogReader(path) as reader:
        origin = reader.run_metadata().run_origin(path)
        if origin == "live":
            # The robots were the plant: their poses are the logged inputs, and every
            # decision is checked against them, as scope `control` checks a simulated run.
            scope, segmenter = "control", None
        if origin == "real":
            raise UsageError(
                f"{path} is a real recording (spice import): there are no simulator decisions "
                "in it to re-derive; re-run it in the simulator with spice replan --strategy S "
                "[--from T], see its state with spice state --at T"
            )
    if scope == "control" and segmenter is not None and can_fork():
        result = _in_segments(path, segmenter)
        if result is not None:
            return result
    recording = log if isinstance(log, Recording) else load_recording(path)
    return _in_sequence(recording, scope)


def _in_segments(path: Path, segmenter: Segmenter) -> ReplayResult | None:
    """The segmented check of a clean, unforked log, or None where it does not apply or pass."""
    with LogReader(path) as log:
        meta = log.run_metadata()
        if meta.fork_ns is not None or meta.config is None:
            return None
        try:
            config = RunConfig.from_json(meta.config).pinned(meta.profile_params)
        except SpiceError:
            return None
        cuts = segmenter.cuts(log, config.period_ms * 1_000_000) if log.report.clean else []
    if not cuts:
        return None
    return check_in_segments(path, config, cuts)


def _in_sequence(recording: Recording, scope: ReplayScope) -> ReplayResult:
    if recording.run.fork_ns is not None and recording.run.parent_origin == "real":
        return _real_fork(recording, scope)
    fork_ns, parent = recording.fork()
    events = recording.events
    check = Checker(events)
    ended = next((e for e in reversed(events) if isinstance(e, RunEnded)), None)
    end = events[-1].t_ns + 1 if ended is None else ended.t_ns
    inputs, plant = fed_events(events[1:], recording.inputs, scope == "control")
    try:
        loop = _loop(parent or recording.config, inputs, plant, check)
        loop.emit([recording.header])
        if parent is not None:
            loop.run(lambda: min(fork_ns, end))
            history = events[: check.index]
            after = history[-1].t_ns if history else 0
            system = replay_system(
                recording.config,
                later(inputs, after),
                None if plant is None else later(plant, after),
            )
            loop = resume(system, history, check.check)
        loop.run(lambda: end)
        if ended is not None:
            loop.emit([ended])
    except End:
        pass
    return _result(recording, check, ended, scope)


def _real_fork(recording: Recording, scope: ReplayScope) -> ReplayResult:
    """A real run's counterfactual forked at T: its history is the recording, taken as it
    is; the seeded system (`spice.runtime.real_fork`) must re-derive every event after it."""
    events, fork = recording.events, logged_fork(recording)
    inputs, plant = fed_events(events[fork.index :], recording.inputs, scope == "control")
    system = replay_system(recording.config, inputs, plant)
    seed = fork.seed(system, recording)
    check = Checker(events, index=fork.index)
    ended = next((e for e in reversed(events) if isinstance(e, RunEnded)), None)
    end = events[-1].t_ns + 1 if ended is None else ended.t_ns
    try:
        loop = fork_loop(system, seed, check.check)
        loop.run(lambda: end)
        if ended is not None:
            loop.emit([ended])
    except End:
        pass
    return _result(recording, check, ended, scope)


def _result(
    recording: Recording, check: Checker, ended: RunEnded | None, scope: ReplayScope
) -> ReplayResult:
    """What a replay checked; Divergence if it stopped short of the log's last event."""
    events = recording.events
    if check.index < len(events):
        raise Divergence(check.index, events[check.index], None)
    return ReplayResult(
        check.index,
        recording.decisions,
        recording.digest,
        ended is not None,
        scope,
        1,
        recording.end_reason,
        recording.run.run_origin(recording.path) == "live",
    )


def _loop(
    config: RunConfig, inputs: Sequence[Event], plant: Sequence[Event] | None, check: Checker
) -> Loop:
    system = replay_system(config, inputs, plant)
    return Loop(system.components, check.check, period_ns=config.period_ms * 1_000_000)
