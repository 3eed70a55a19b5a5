"""Systems rebuilt from a log: to replay it, to go on from a time in it, to see its state.

Every one is the live system of the run's config (`assemble`) with the log
folded in by the kernel's one fold (`Projection.fold`); they differ only in
what takes the operator's and the plant's places:

- `replay_system`: feeds of the recorded inputs, and with the control scope
  of the simulator's recorded events (`spice.runtime.feeds`);
- `counterfactual_system`: an operator that switches carriers on and injects
  faults as recorded, but decides its own rescues (the new run's testers);
- `fold`: the live system itself, for the state at a time (`spice state`).

`resume` folds a history into a system and positions its loop after it.
"""

from __future__ import annotations

from bisect import bisect_right
from collections.abc import Callable, Sequence
from operator import attrgetter

from spice.events import Event, FaultInjected, Pose
from spice.kernel.config import RunConfig
from spice.kernel.loop import Loop
from spice.runtime.assemble import System, assemble
from spice.runtime.feeds import InputFeed, PlantFeed
from spice.runtime.recording import Recording

__all__ = ["counterfactual_system", "fold", "later", "replay_system", "resume"]

_T_NS = attrgetter("t_ns")


def replay_system(
    config: RunConfig, inputs: Sequence[Event], plant: Sequence[Event] | None = None
) -> System:
    """The system of `config` fed the recorded `inputs`, and with `plant` the plant's events."""
    return assemble(
        config,
        operator=InputFeed(inputs),
        plant=None if plant is None else PlantFeed(plant),
    )


def counterfactual_system(config: RunConfig, inputs: Sequence[Event]) -> System:
    """The system of `config` with the recorded external inputs: joins and faults.

    The parent run's rescues are not fed: the new run's operator decides its
    own, as the testers would have.
    """
    external = [e for e in inputs if not (e.source == "operator" and _is_rescue(e))]
    return assemble(config, recorded=external)


def _is_rescue(event: Event) -> bool:
    return isinstance(event, Pose) or (
        isinstance(event, FaultInjected) and event.kind == "moved_clear"
    )


def later(events: Sequence[Event], after_ns: int) -> Sequence[Event]:
    """The events (in log order) recorded after `after_ns`."""
    return events[bisect_right(events, after_ns, key=_T_NS) :]


def resume(system: System, history: Sequence[Event], sink: Callable[[Event], None]) -> Loop:
    """A loop over `system` with `history` folded in, at the first period after it."""
    loop = Loop(system.components, sink, period_ns=system.config.period_ms * 1_000_000)
    loop.projection.fold(history)
    loop.resume_after(history[-1].t_ns if history else 0)
    return loop


def fold(recording: Recording, until_ns: int) -> tuple[System, Loop]:
    """The run's live system with every recorded event before `until_ns` folded in.

    The loop is positioned at the first period at or after `until_ns`, ready
    to continue.
    """
    system = assemble(recording.config)
    loop = Loop(system.components, lambda e: None, period_ns=recording.config.period_ms * 1_000_000)
    events = recording.events
    loop.projection.fold(events[: bisect_right(events, until_ns - 1, key=_T_NS)])
    loop.resume_at(until_ns)
    return system, loop
