"""The strategy registry: a traffic strategy is a value, found by its name.

A `Strategy` names everything that differs between the report's strategies:
the traffic component that plans, the component that moves queue points (or
none: static points), the planners its plans carry and how the plant follows
each (stepped cell by cell, or a path followed), and whether the operator
rescues stuck carriers. Nothing outside this module and the strategies' own
modules compares a strategy's name; they ask its `Strategy`.

Strategies are registered in two ways:

- as an entry point of the group `spice.strategies` (a package's
  `pyproject.toml`: `stap = "spice.traffic.stap.strategy:STAP"`), loaded the
  first time its name is looked up; SPICE's own three are registered so;
- in the process, with `register(Strategy(...))` (a notebook, a test).

A new planner is then one module (its component and its `Strategy`) and one
registration.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from functools import cache
from importlib.metadata import EntryPoint, entry_points
from typing import TYPE_CHECKING, Any, Literal, TypeVar

from spice.errors import UsageError
from spice.kernel.choices import QueueKind, SchemeName
from spice.kernel.component import Component
from spice.kernel.roles import Traffic
from spice.profiles import Profile
from spice.sim.localisation import Localiser

if TYPE_CHECKING:
    # For annotations only: the command line reads the registry's names, and
    # importing the floor (scipy) would slow every command's start.
    from spice.floor import OccupancyMap, WorkstationGeometry
    from spice.scenario import Scenario

__all__ = [
    "GROUP",
    "PlanKind",
    "Site",
    "Strategy",
    "plan_kinds",
    "register",
    "registered",
    "strategy",
    "strategy_names",
]

#: The entry point group strategies are registered in.
GROUP = "spice.strategies"

PlanKind = Literal["steps", "path"]
"""How a plan's waypoints are meant: `steps`, waypoint i is the cell at step
`start_step + i` of a synchronised execution (STAP); `path`, a path to follow
at the carrier's own pace (FPSP, straight lines)."""

_T = TypeVar("_T")


@dataclass
class Site:
    """What a strategy's components are built from: the run's floor and settings.

    `part(key, make)` builds a derived part once per site, so components that
    need the same costly one (a planner's graph, the STAP cells) share it.
    """

    scenario: Scenario
    """The run's scenario, with the run's carrier count."""
    geometry: Mapping[str, WorkstationGeometry]
    floor_map: OccupancyMap
    parking: tuple[tuple[float, float], ...]
    """Centres of the parking cells: where idle carriers wait, and rescued ones are put."""
    priority: SchemeName = "fixed"
    """The priority scheme of a prioritised planner (report 4.4.4)."""
    profile: Profile = field(default_factory=Profile)
    """How close to the real lab the run behaves (`spice.profiles`)."""
    localiser: Localiser | None = None
    """The localisation error the control system sees, where the profile has one."""
    seed: int = 0
    """The run's seed, for the draws a component makes from its own streams."""
    _parts: dict[str, Any] = field(default_factory=dict, repr=False)

    def part(self, key: str, make: Callable[[], _T]) -> _T:
        """The part named `key`, made by `make()` the first time it is asked for."""
        if key not in self._parts:
            self._parts[key] = make()
        found: _T = self._parts[key]
        return found


@dataclass(frozen=True)
class Strategy:
    """A traffic strategy: its components and the rules that go with them."""

    name: str
    """As the command line, campaigns and the report name it (`stap`, `fpsp-dq`)."""
    summary: str
    """One line for help and error messages."""
    traffic: Callable[[Site], Traffic]
    """The traffic component: plans the carriers' paths (source id: its `name`)."""
    planners: Mapping[str, PlanKind]
    """The `PlanEmitted.planner` names its plans carry, each with its kind; the first
    is its own planner (the others are helpers, such as straight lines)."""
    queues: QueueKind = "static"
    queue_points: Callable[[Site], Component] | None = None
    """With dynamic queues, the component that moves the queue points."""
    rescues: bool = False
    """Whether the operator lifts stuck carriers clear, as the report's testers did in the
    FPSP runs (report 5.2.2)."""

    def __post_init__(self) -> None:
        if not self.planners:
            raise TypeError(f"strategy {self.name!r} names no planner")
        if (self.queues == "dynamic") != (self.queue_points is not None):
            raise TypeError(
                f"strategy {self.name!r}: dynamic queues need a queue_points component, "
                "and only dynamic ones have one"
            )

    @property
    def planner(self) -> str:
        """The planner of this strategy's own plans."""
        return next(iter(self.planners))

    @property
    def stepped(self) -> bool:
        """Whether its plans are executed in synchronised steps (STAP) rather than followed."""
        return self.planners[self.planner] == "steps"


_REGISTERED: dict[str, Strategy] = {}


def register(strategy: Strategy) -> Strategy:
    """Register `strategy` in this process; TypeError if its name is taken by another."""
    known = _REGISTERED.get(strategy.name)
    if known is not None and known is not strategy:
        raise TypeError(f"strategy {strategy.name!r} is registered already")
    _REGISTERED[strategy.name] = strategy
    return strategy


@cache
def _entry_points() -> dict[str, EntryPoint]:
    found: dict[str, EntryPoint] = {}
    for ep in entry_points(group=GROUP):
        if ep.name in found and found[ep.name].value != ep.value:
            raise TypeError(
                f"strategy {ep.name!r} is registered twice: {found[ep.name].value} and {ep.value}"
            )
        found[ep.name] = ep
    return found


def strategy_names() -> tuple[str, ...]:
    """Every strategy's name, in registration order, without loading any."""
    return tuple(dict.fromkeys([*_entry_points(), *_REGISTERED]))


def strategy(name: str) -> Strategy:
    """The strategy called `name`; UsageError listing the known ones if there is none."""
    found = _REGISTERED.get(name)
    if found is not None:
        return found
    ep = _entry_points().get(name)
    if ep is None:
        known = ", ".join(strategy_names()) or "none (is SPICE installed? pip install -e .)"
        raise UsageError(f"--strategy {name!r}: expected one of {known}")
    loaded = ep.load()
    if not isinstance(loaded, Strategy) or loaded.name != name:
        raise TypeError(f"entry point {name} = {ep.value} is not a Strategy named {name!r}")
    return register(loaded)


def registered() -> tuple[Strategy, ...]:
    """Every strategy, loaded, in registration order."""
    return tuple(strategy(name) for name in strategy_names())


def plan_kinds() -> dict[str, PlanKind]:
    """Every registered planner's name with its plan kind (a plan of another is a path)."""
    kinds: dict[str, PlanKind] = {}
    for s in registered():
        for planner, kind in s.planners.items():
            if kinds.setdefault(planner, kind) != kind:
                raise TypeError(f"planner {planner!r} is registered with two plan kinds")
    return kinds
