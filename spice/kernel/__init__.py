"""The kernel: what every part of the live system is built on, and nothing of its own.

- `component`: the contract. A component folds events into its state in
  `apply` handlers and emits decisions from `react` handlers and `tick`;
  handlers are typed by the event they take.
- `fold`: the one fold (`Projection`, `project`) that live runs, replay,
  forks, snapshots and `spice state` share.
- `loop`: the run loop: the clock, the order of delivery, the sink.
- `strategies`: the registry of traffic strategies, by name.
- `roles`: the roles the runtime asks questions of (`Traffic`, `Plant`).
- `config`, `choices`: what configures a run, and the closed sets of names in it.
"""

from spice.kernel.component import Component, Emitted, applies, reacts
from spice.kernel.config import RunConfig
from spice.kernel.fold import Projection, project
from spice.kernel.loop import CascadeError, Loop, Pace
from spice.kernel.roles import Plant, Traffic
from spice.kernel.strategies import (
    PlanKind,
    Site,
    Strategy,
    plan_kinds,
    register,
    registered,
    strategy,
    strategy_names,
)

__all__ = [
    "CascadeError",
    "Component",
    "Emitted",
    "Loop",
    "Pace",
    "PlanKind",
    "Plant",
    "Projection",
    "RunConfig",
    "Site",
    "Strategy",
    "Traffic",
    "applies",
    "plan_kinds",
    "project",
    "reacts",
    "register",
    "registered",
    "strategy",
    "strategy_names",
]
