"""Replay a recorded run, fold it to any time, and fork it.

A run's log is its inputs (the events of the sources its metadata names as
inputs: the operator's joins, faults) and its decisions (everything else).
Because every component is a deterministic reducer whose state is the fold of
the log so far, the same components fed the same inputs must emit the same
decisions, in the same order, bit for bit:

- `replay` feeds the inputs through freshly built components and checks every
  event they emit against the recorded one, stopping at the first divergence.
  With scope `control` the plant (the simulator) is taken as recorded, as a real
  robot's poses would be: its events are fed in its place in the tick order and
  every decision of the control system (swarm manager, allocators, workstations,
  carriers' state machines, planners, queues) is re-derived and checked against
  that recorded world. It checks less (not the simulator's own physics) and runs
  several times faster, since simulating is most of a run's work;
- `fold` applies the recorded events up to a time to the components, giving
  the whole system state at that time (`spice state`);
- `fork` folds up to a time, then lets components built from another config
  (a swapped allocator, or strategy) continue from there (`spice replan`).
"""

from __future__ import annotations

from bisect import bisect_right
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from operator import attrgetter

import msgspec
import numpy as np

from spice.errors import SpiceError
from spice.events import Event, FaultInjected, Pose, RunEnded
from spice.runtime.choices import SCOPES
from spice.runtime.component import Component, Emitted
from spice.runtime.loop import Loop
from spice.runtime.operator import Operator
from spice.runtime.recording import Recording, decision_digest, load_recording
from spice.runtime.simulation import RunConfig, build
from spice.scenario import load_scenario

__all__ = [
    "SCOPES",
    "Divergence",
    "Recording",
    "ReplayResult",
    "decision_digest",
    "fold",
    "load_recording",
    "replay",
]

#: The source of the plant's events: the simulator's poses and contacts.
PLANT = "sim"


class Divergence(SpiceError):
    """A re-derived event differs from the recorded one."""

    def __init__(self, index: int, recorded: Event | None, derived: Event | None) -> None:
        self.index = index
        self.recorded = recorded
        self.derived = derived
        some = recorded or derived
        assert some is not None
        what = f"{type(some).__name__} from {some.source!r} on {some.topic}"
        super().__init__(
            f"event {index} at t={some.t_ns / 1e9:.3f} s ({what}): "
            f"recorded {_show(recorded)}, re-derived {_show(derived)}"
        )


def _show(event: Event | None) -> str:
    if event is None:
        return "nothing (the log ends)"
    return msgspec.json.encode(event).decode()


class InputFeed(Component):
    """In the operator's place: the recorded inputs at their times, first in each period."""

    name = "operator"

    def __init__(self, inputs: Sequence[Event]) -> None:
        """`inputs` in time order, as a log holds them (`LogReader` yields log-time order).

        An event recorded between periods is never delivered, as live.
        """
        events = tuple(inputs)
        # One dict lookup a period: the plant's feed has events in every one.
        times = np.fromiter(map(_T_NS, events), dtype=np.int64, count=len(events))
        starts = [0, *(np.flatnonzero(times[1:] != times[:-1]) + 1).tolist()]
        stops = [*starts[1:], len(events)]
        self._at: dict[int, Sequence[Event]] = {
            int(times[a]): events[a:b] for a, b in zip(starts, stops, strict=True) if b > a
        }

    def tick(self, t_ns: int) -> Emitted:
        """The inputs recorded at this period's start."""
        return self._at.get(t_ns, ())


_T_NS = attrgetter("t_ns")


class PlantFeed(InputFeed):
    """In the simulator's place: its recorded events, at its turn in each period."""

    name = PLANT


@dataclass
class ReplayResult:
    """What a replay checked."""

    events: int
    decisions: int
    digest: str
    complete: bool
    """False when the log ended before the run did (a crashed run, checked up to its end)."""
    scope: str = "all"
    """`all`: every event re-derived; `control`: the plant's events taken as recorded."""
    segments: int = 1
    """In how many time segments (cores) the run was checked."""
    end_reason: str = ""
    """Why the log ends before the run did, when it does (`complete` is False)."""


class _End(Exception):
    """The recorded events are exhausted: stop the loop."""


class _Checker:
    """The loop's sink in a replay: every event must be the recorded one at its index."""

    def __init__(self, recorded: Sequence[Event]) -> None:
        self.recorded = recorded
        self.index = 0
        self._encode = msgspec.json.Encoder().encode

    def __call__(self, event: Event) -> None:
        index = self.index
        try:
            expected = self.recorded[index]
        except IndexError:
            raise _End from None
        # A fed input comes back as the very object recorded; a re-derived
        # event must encode to the same bytes (which `==` alone would not
        # hold to: 0.0 == -0.0).
        if event is not expected and (
            type(event) is not type(expected) or self._encode(event) != self._encode(expected)
        ):
            raise Divergence(index, expected, event)
        self.index = index + 1


def replay(recording: Recording, scope: str = "all", *, jobs: int = 1) -> ReplayResult:
    """Re-derive every decision of a recorded run from its inputs; Divergence at the first mismatch.

    A forked run (`spice replan --from T`) is replayed as it was made: its
    parent's configuration up to the fork, its own from there on. With
    `scope="control"` the simulator's events are fed as recorded instead of
    re-simulated (see the module docstring); the digest is the same either way,
    since it covers the same recorded events. With `jobs` > 1 a control-scope
    replay is checked in time segments on that many cores (see
    `spice.runtime.segments`); it finds the same divergence, at the same event.
    """
    if scope not in SCOPES:
        raise SpiceError(f"replay scope {scope!r}: expected one of {', '.join(SCOPES)}")
    if jobs < 1:
        raise SpiceError(f"replay jobs {jobs}: expected at least 1")
    plant = scope == "control"
    fork_ns, parent = recording.fork()
    events = recording.events
    check = _Checker(events)
    ended = next((e for e in reversed(events) if isinstance(e, RunEnded)), None)
    end = events[-1].t_ns + 1 if ended is None else ended.t_ns
    inputs, simulated = _fed(recording, plant)
    segments = 1
    try:
        if simulated is not None and parent is None and jobs > 1:
            segments = _check_in_segments(recording, inputs, simulated, check, jobs, end)
        else:
            loop = system(parent or recording.config, inputs, check, plant=simulated)
            loop.emit([recording.header])
            if parent is not None:
                loop.run(lambda: min(fork_ns, end))
                history = events[: check.index]
                loop = continue_as(recording.config, history, inputs, check, plant=simulated)
            loop.run(lambda: end)
            if ended is not None:
                loop.emit([ended])
    except _End:
        pass
    if check.index < len(events):
        raise Divergence(check.index, events[check.index], None)
    return ReplayResult(
        check.index,
        recording.decisions,
        recording.digest,
        ended is not None,
        scope,
        segments,
        recording.end_reason,
    )


def _check_in_segments(
    recording: Recording,
    inputs: Sequence[Event],
    plant: Sequence[Event],
    check: _Checker,
    jobs: int,
    end_ns: int,
) -> int:
    """Check in segments on `jobs` cores where workers can be forked; the segments used."""
    from spice.runtime import segments  # it builds on this module

    period = recording.config.period_ms * 1_000_000
    parts = segments.segments_of(recording.events, jobs, period, end_ns)
    if len(parts) == 1 or not segments.can_fork():
        parts = [segments.Segment(0, len(recording.events), 0, end_ns)]
    segments.check_in_segments(recording, inputs, plant, parts, check)
    return len(parts)


def _fed(recording: Recording, plant: bool) -> tuple[list[Event], list[Event] | None]:
    """The recorded inputs after the header, and with `plant` the simulator's events."""
    return _fed_events(recording.events[1:], recording.inputs, plant)


def _fed_events(
    events: Sequence[Event], inputs: frozenset[str], plant: bool
) -> tuple[list[Event], list[Event] | None]:
    """The inputs among `events` (but the run's end), and with `plant` the simulator's."""
    fed: list[Event] = []
    simulated: list[Event] = []
    # One pass: the run's events are most of a replay's memory, and each pass
    # over them costs its cache misses.
    for event in events:
        source = event.source
        if source in inputs:
            if type(event) is not RunEnded:
                fed.append(event)
        elif plant and source == PLANT:
            simulated.append(event)
    return fed, (simulated if plant else None)


def system(
    config: RunConfig,
    inputs: Sequence[Event],
    sink: Callable[[Event], None],
    *,
    counterfactual: bool = False,
    plant: Sequence[Event] | None = None,
    components: Sequence[Component] | None = None,
) -> Loop:
    """A loop over the components of `config` fed the recorded inputs instead of an operator.

    In a replay every recorded input is fed back. In a `counterfactual` the
    external inputs are (the carriers' joins and the faults), but not the
    operator's rescues of the parent run: the new run's operator decides its
    own, as the testers would have. With `plant` (the simulator's recorded
    events), a feed of them takes the simulator's place. `components`, from
    `prebuilt(config)`, are used instead of building them here.
    """
    assert plant is None or not counterfactual, "a counterfactual re-simulates its world"
    if components is not None:
        assert not counterfactual and plant is not None, "prebuilt for a control replay"
        parts = [_filled(c, inputs, plant) for c in components]
    else:
        feed = None if plant is None else PlantFeed(plant)
        parts, operator = build(config, load_scenario(config.scenario), plant=feed)
        if counterfactual:
            external = [e for e in inputs if not (e.source == "operator" and _is_rescue(e))]
            parts[0] = Operator(
                operator.to_join, operator.start, operator.duration_ns, operator.rescue, external
            )
        else:
            parts[0] = InputFeed(inputs)
    if isinstance(sink, _Checker):
        # The loop calls its sink for every event: a bound method is called
        # faster than an instance's __call__ (3 ms of a 5-carrier replay).
        sink = sink.__call__
    return Loop(parts, sink, period_ns=config.period_ms * 1_000_000)


def prebuilt(config: RunConfig) -> list[Component]:
    """The components a control replay of `config` runs, with empty feeds `system` fills.

    Built ahead of the log, they can be shared: a replay in segments builds
    them once before forking instead of once in every process.
    """
    components, _ = build(config, load_scenario(config.scenario), plant=PlantFeed(()))
    components[0] = InputFeed(())
    return components


def _filled(component: Component, inputs: Sequence[Event], plant: Sequence[Event]) -> Component:
    if type(component) is InputFeed:
        return InputFeed(inputs)
    if type(component) is PlantFeed:
        return PlantFeed(plant)
    return component


def _is_rescue(event: Event) -> bool:
    return isinstance(event, Pose) or (
        isinstance(event, FaultInjected) and event.kind == "moved_clear"
    )


def continue_as(
    config: RunConfig,
    history: Sequence[Event],
    inputs: Sequence[Event],
    sink: Callable[[Event], None],
    *,
    counterfactual: bool = False,
    plant: Sequence[Event] | None = None,
    components: Sequence[Component] | None = None,
) -> Loop:
    """Components of `config` with `history` folded in, positioned to go on after it.

    The recorded inputs (and `plant` events) after the history are fed at their times.
    """
    after = history[-1].t_ns if history else 0
    later = [e for e in inputs if e.t_ns > after]
    if plant is not None:
        plant = plant[bisect_right(plant, after, key=_T_NS) :]
    loop = system(
        config, later, sink, counterfactual=counterfactual, plant=plant, components=components
    )
    for event in history:
        for apply in loop.appliers.get(type(event), ()):
            apply(event)
    period = loop.period_ns
    loop.now_ns = (after // period + 1) * period
    return loop


def fold(recording: Recording, until_ns: int) -> tuple[list[Component], Loop]:
    """The run's components with every recorded event before `until_ns` applied.

    The loop is positioned at the first period at or after `until_ns`, ready
    to continue.
    """
    config = recording.config
    components, _ = build(config, load_scenario(config.scenario))
    loop = Loop(components, lambda e: None, period_ns=config.period_ms * 1_000_000)
    appliers = loop.appliers
    for event in _before(recording.events, until_ns):
        for apply in appliers.get(type(event), ()):
            apply(event)
    period = loop.period_ns
    loop.now_ns = -(-until_ns // period) * period
    return components, loop


def _before(events: Sequence[Event], until_ns: int) -> Iterator[Event]:
    for event in events:
        if event.t_ns >= until_ns:
            return
        yield event
