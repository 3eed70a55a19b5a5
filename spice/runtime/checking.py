"""What a replay checks: every event a re-built system emits against the recorded one.

A run's log is its inputs (the events of the sources its metadata names as
inputs: the operator's joins, faults) and its decisions (everything else).
Every component is a deterministic reducer whose state is the fold of the log
so far, so the same components fed the same inputs must emit the same
decisions, in the same order, bit for bit. `Checker` is the sink a replay's
loop writes to: each event must encode to the recorded one's bytes.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import msgspec

from spice.errors import SpiceError
from spice.events import Event, RunEnded
from spice.kernel.choices import ReplayScope
from spice.runtime.feeds import PLANT

__all__ = ["Checker", "Divergence", "End", "ReplayResult", "fed_events"]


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


@dataclass
class ReplayResult:
    """What a replay checked."""

    events: int
    decisions: int
    digest: str
    complete: bool
    """False when the log ended before the run did (a crashed run, checked up to its end)."""
    scope: ReplayScope = "all"
    """`all`: every event re-derived; `control`: the plant's events taken as recorded."""
    segments: int = 1
    """In how many time segments (processes) the run was checked."""
    end_reason: str = ""
    """Why the log ends before the run did, when it does (`complete` is False)."""
    live: bool = False
    """A run on ROS 2 robots: the plant's events are the robots' poses, its inputs."""


class End(Exception):
    """The recorded events are exhausted: stop the loop."""


class Checker:
    """The loop's sink in a replay: every event must be the recorded one at its index."""

    def __init__(self, recorded: Sequence[Event], index: int = 0) -> None:
        self.recorded = recorded
        self.index = index
        self._encode = msgspec.json.Encoder().encode

    def check(self, event: Event) -> None:
        """Divergence unless `event` is the recorded one; End when none is left."""
        index = self.index
        try:
            expected = self.recorded[index]
        except IndexError:
            raise End from None
        # A fed input comes back as the very object recorded; a re-derived
        # event must encode to the same bytes (which `==` alone would not
        # hold to: 0.0 == -0.0).
        if event is not expected and (
            type(event) is not type(expected) or self._encode(event) != self._encode(expected)
        ):
            raise Divergence(index, expected, event)
        self.index = index + 1


def fed_events(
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
