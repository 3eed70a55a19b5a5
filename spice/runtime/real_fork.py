"""A real run forked at T: the simulated world starts from the state the recording reached.

The recording's state at T is the fold `spice state --at T` shows
(`spice.runtime.recorded_world`). The simulated system is started from it in
two parts:

- a *seed*, events in the simulator's own vocabulary that, folded into a fresh
  system (no reactions), give every component that state: the workstations
  registered and in their states; each carrier on, registered, with its task
  and the steps done on it, at its workstation's queue point or inside it, a
  processing under way timed from when it really started. The seed is not
  written to the log: the history before T is, verbatim, and the seed is
  derived from it again on replay, by this same code;
- at the first period at or after T, `ForkStart` emits what the carriers do
  when the new strategy takes over: each one's goal (its queue point, the
  processing or exit pose, a parking spot) or request (a workstation, its
  registration), and a `FaultInjected` (kind `moved_to_fit`) for every pose
  that had to be moved to fit the strategy (`spice.runtime.real_poses`).
  These are decisions, checked on replay like any other.

What the recording does not say is chosen and listed in the log's metadata
(`derived.fork`): a task's product variant (the recording names none) is the
first of the allocator's cycle, from the task's id on, that the steps done
fit; a carrier whose workstation is unknown, or whose queue is full in the new
layout, asks for a workstation again; a workstation is registered at the fork
if the recording never registered it. The task ids go on after the
recording's largest.
"""

from __future__ import annotations

import json
from bisect import bisect_left
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from operator import attrgetter
from typing import TYPE_CHECKING

from spice.events import Event
from spice.kernel.component import Component, Emitted
from spice.kernel.loop import Loop
from spice.runtime.assemble import System
from spice.runtime.real_seed import MOVED, Seed, seed_of
from spice.runtime.recorded_world import RecordedWorld, calls_of, world_at
from spice.swarm import TaskAllocator

if TYPE_CHECKING:
    from spice.runtime.recording import Recording

__all__ = [
    "MOVED",
    "ForkStart",
    "LoggedFork",
    "Seed",
    "first_calls",
    "fork_index",
    "fork_loop",
    "logged_fork",
    "prepare_fork",
    "world_before",
]

_T_NS = attrgetter("t_ns")


class ForkStart(Component):
    """At the fork's period, what the carriers do as the new strategy takes over; source
    `fork` for the moves."""

    name = "fork"

    def __init__(self, at_ns: int, live: Sequence[Event]) -> None:
        self.at_ns = at_ns
        self.live = tuple(live)

    def tick(self, t_ns: int) -> Emitted:
        """The seed's live events, once, at the fork's period."""
        return self.live if t_ns == self.at_ns else ()


def fork_index(events: Sequence[Event], fork_ns: int) -> int:
    """How many of `events` (in log order) come before `fork_ns`: the kept history."""
    return bisect_left(events, fork_ns, key=_T_NS)


def prepare_fork(
    system: System,
    history: Sequence[Event],
    fork_ns: int,
    calls_after: Mapping[str, tuple[int, str]],
    renamed: Mapping[str, str] | None = None,
    context: str = "",
) -> Seed:
    """The seed of `system` for the state `history` (a real run's events before `fork_ns`)
    reaches, its carriers `renamed` (recorded id -> simulated id); `ForkStart` is put
    first in the system's components. `calls_after` is each carrier's first call into a
    workstation at or after the fork (`first_calls`): where a queued carrier waited.
    `context` prefixes an error's message."""
    period_ns = system.config.period_ms * 1_000_000
    at_ns = -(-fork_ns // period_ns) * period_ns
    world = world_before(history, fork_ns - 1, calls_after, renamed or {})
    seed = seed_of(world, system, at_ns, history, context)
    system.components.insert(0, ForkStart(at_ns, seed.live))
    return seed


def world_before(
    history: Sequence[Event],
    at_ns: int,
    calls_after: Mapping[str, tuple[int, str]],
    renamed: Mapping[str, str],
) -> RecordedWorld:
    """The recorded world of a fork's `history` at `at_ns`, knowing where the carriers queued
    at the fork were called in later (`calls_after`), its carriers `renamed`."""
    calls = calls_of(history)
    for carrier, call in calls_after.items():
        calls.setdefault(carrier, []).append(call)
    return world_at(history, at_ns, calls).renamed(renamed)


@dataclass(frozen=True)
class LoggedFork:
    """What a real run's counterfactual log says of its fork (metadata `fork_ns`, `derived`)."""

    fork_ns: int
    index: int
    """How many of the log's events come before the fork, its header included."""
    calls_after: dict[str, tuple[int, str]]
    renamed: dict[str, str]

    def seed(self, system: System, recording: Recording) -> Seed:
        """`prepare_fork` of `system` with this fork's history from `recording`."""
        return prepare_fork(
            system, recording.events[1 : self.index], self.fork_ns, self.calls_after,
            self.renamed, f"{recording.path}: ",
        )  # fmt: skip


def logged_fork(recording: Recording) -> LoggedFork:
    """The fork of a real run's counterfactual, as its log records it."""
    fork_ns = recording.run.fork_ns
    assert fork_ns is not None
    derived = json.loads(recording.run.derived or "{}")
    calls = {c: (int(t), ws) for c, (t, ws) in derived.get("calls_after_fork", {}).items()}
    return LoggedFork(
        fork_ns, fork_index(recording.events, fork_ns), calls, derived.get("renamed", {})
    )


def first_calls(events: Sequence[Event], fork_ns: int) -> dict[str, tuple[int, str]]:
    """Each carrier's first call into a workstation at or after `fork_ns` in a recording."""
    return {
        carrier: next(c for c in calls if c[0] >= fork_ns)
        for carrier, calls in sorted(calls_of(events).items())
        if calls[-1][0] >= fork_ns
    }


def fork_loop(system: System, seed: Seed, sink: Callable[[Event], None]) -> Loop:
    """A loop over `system` (made ready by `prepare_fork`) with the seed folded in, at the
    fork's period."""
    loop = Loop(system.components, sink, period_ns=system.config.period_ms * 1_000_000)
    loop.projection.fold(seed.fold)
    # The allocator's ids go on after every task the recording gave out, not only
    # those in progress (which the seed folded).
    for c in system.components:
        if isinstance(c, TaskAllocator):
            c.next_task = max(c.next_task, seed.next_task)
    loop.resume_at(seed.at_ns)
    return loop
