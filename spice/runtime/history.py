"""The history a later segment's worker folds: the log before its start, less spent poses.

Where every `Pose` applier of the system is declared `latest_wins` (it only
overwrites the carrier's position, and no applier reads one: the control
system's `Carriers._pose` and `TracksPositions._track_pose`; not the
simulator's or the operator's, which keep what poses did before), a pose
followed by a later pose of the same carrier changes nothing in the fold, and
the state before a time S is the fold of every event before S but those
poses. The kernel checks the declaration (`Projection.latest_wins`).

Poses are most of a log (80% at 5 carriers, more with more), so a worker that
folds the history before its segment reads only the other topics up to the
last `WINDOW_NS` before S, and everything in that window, where each carrier's
last pose is. `tests/runtime/test_history.py` checks that the two folds are
the same state, for every strategy.

Where the window does not hold a pose of every carrier that has joined (one
switched off, or a gap in its poses), or some Pose applier is not
`latest_wins`, the whole history is read instead.
"""

from __future__ import annotations

from spice.events import CarrierJoined, Event, Pose
from spice.kernel.fold import Projection
from spice.log import LogReader
from spice.runtime.recording import check_readable

__all__ = ["WINDOW_NS", "history_before"]

#: How far before a segment's start every pose is read (a carrier's poses come
#: every control period).
WINDOW_NS = 2_000_000_000


def history_before(log: LogReader, start_ns: int, projection: Projection) -> list[Event]:
    """The events before `start_ns` to fold into `projection`'s components for the state at
    `start_ns`, in log order. LogError if some of them cannot be read.
    """
    if not projection.latest_wins(Pose):
        return _read(log, None, 0, start_ns)
    edge = max(start_ns - WINDOW_NS, 0)
    others = [topic for topic in log.topics() if topic != Pose.topic]
    early = _read(log, others, 0, edge)
    window = _read(log, None, edge, start_ns)
    joined = {e.carrier for e in (*early, *window) if type(e) is CarrierJoined}
    posed = {e.carrier for e in window if type(e) is Pose}
    if not joined <= posed:
        return _read(log, None, 0, start_ns)
    return early + window


def _read(log: LogReader, topics: list[str] | None, start_ns: int, end_ns: int) -> list[Event]:
    events: list[Event] = []
    for batch in log.event_batches(topics, start_ns, end_ns):
        events += batch[0]
    check_readable(log.path, log.report)
    return events
