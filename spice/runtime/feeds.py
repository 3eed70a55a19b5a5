"""Recorded events fed back in a component's place, at the times they were recorded.

A replay puts `InputFeed` in the operator's place (the run's inputs: joins,
faults, rescues) and, checking the control system alone, `PlantFeed` in the
simulator's (its poses and contacts, as a real robot's would be): each feed
emits the events recorded at a period's start when its turn in the tick
order comes, so every other component sees them as it did in the run.
"""

from __future__ import annotations

from collections.abc import Sequence
from operator import attrgetter

import numpy as np

from spice.events import Event
from spice.kernel.component import Component, Emitted

__all__ = ["PLANT", "InputFeed", "PlantFeed"]

#: The source of the plant's events: the simulator's poses and contacts.
PLANT = "sim"

_T_NS = attrgetter("t_ns")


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


class PlantFeed(InputFeed):
    """In the simulator's place: its recorded events, at its turn in each period."""

    name = PLANT
