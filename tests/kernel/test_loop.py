"""The run loop: fold on emission, breadth-first reactions, realtime pacing, runaway cascades."""

from __future__ import annotations

from typing import ClassVar

import pytest

from spice.events import Event, Heartbeat, StateChanged
from spice.kernel.component import Component, Emitted, applies, reacts
from spice.kernel.loop import CascadeError, Loop, Pace


class Echo(Component):
    """Counts heartbeats it has folded and answers each with a state change."""

    name: ClassVar[str] = "echo"

    def __init__(self) -> None:
        self.seen = 0
        self.seen_when_reacting: list[int] = []

    @applies
    def _count(self, event: Heartbeat) -> None:
        self.seen += 1

    @reacts
    def _answer(self, event: Heartbeat) -> Emitted:
        self.seen_when_reacting.append(self.seen)
        return (StateChanged(t_ns=event.t_ns, source="echo", old="a", new="b"),)


def test_events_are_folded_when_emitted_and_reacted_to_in_order() -> None:
    log: list[Event] = []
    echo = Echo()
    loop = Loop([echo], log.append, period_ns=100)
    loop.emit([Heartbeat(t_ns=0, source="x"), Heartbeat(t_ns=0, source="y")])
    # Both were folded before the first reaction: decisions see the log so far.
    assert echo.seen_when_reacting == [2, 2]
    assert [type(e).__name__ for e in log] == [
        "Heartbeat",
        "Heartbeat",
        "StateChanged",
        "StateChanged",
    ]


def test_realtime_pacing_sleeps_until_the_wall_clock_catches_up() -> None:
    now = [100.0]
    slept: list[float] = []

    def sleep(s: float) -> None:
        slept.append(round(s, 6))
        now[0] += s

    loop = Loop([], lambda e: None, period_ns=250_000_000, pace=Pace(True, sleep, lambda: now[0]))
    loop.run(lambda: 1_000_000_000)
    assert slept == [0.25, 0.25, 0.25]
    assert loop.now_ns == 1_000_000_000


class Loud(Component):
    name: ClassVar[str] = "loud"

    @reacts
    def _again(self, event: Heartbeat) -> Emitted:
        return (Heartbeat(t_ns=event.t_ns, source="loud"),)


def test_components_answering_each_other_without_end_are_stopped() -> None:
    loop = Loop([Loud()], lambda e: None, period_ns=100)
    with pytest.raises(CascadeError, match="without end"):
        loop.emit([Heartbeat(t_ns=0, source="x")])
