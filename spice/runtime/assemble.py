"""Assemble the live system of a run: its components, in the order they tick.

The operator (switches carriers on), the swarm manager, the task allocator,
the workstation allocator, the strategy's queue point component if it has
one (before the workstations, so a point handed out is where the field has
put it), the workstations, the carriers, the strategy's traffic component
and the plant (the simulator). Each control period the decisions of the
earlier ones are visible to the later ones; the plant moves the carriers last.

The strategy decides the traffic and queue components and whether the
operator rescues stuck carriers (`spice.kernel.strategies`); nothing here
tests its name. A replay puts feeds of the recorded events in the operator's
and the plant's places (`spice.runtime.feeds`).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from spice.errors import ConfigError
from spice.events import Event
from spice.fleets.operator import Operator
from spice.fleets.simulator import Simulator, World
from spice.floor import FREE
from spice.kernel.component import Component
from spice.kernel.config import RunConfig
from spice.kernel.roles import Traffic
from spice.kernel.strategies import Site, Strategy, plan_kinds, strategy
from spice.production.carrier import Carriers, StationPoses
from spice.production.workstation import StationSpec, Workstations
from spice.scenario import Scenario, load_scenario
from spice.swarm import SwarmManager, TaskAllocator, WorkstationAllocator
from spice.swarm.allocators import Station
from spice.traffic.stap.strategy import layout_of

__all__ = ["System", "assemble", "site_of"]

_S = 1_000_000_000


@dataclass
class System:
    """A run's components in tick order, and which of them play the roles the runtime asks."""

    components: list[Component]
    config: RunConfig
    strategy: Strategy
    site: Site
    operator: Component
    """The live `Operator`, or a feed of the recorded inputs in its place."""
    traffic: Traffic
    plant: Component
    """The simulator, or a feed of its recorded events in its place."""

    def with_components(self, components: list[Component]) -> System:
        """This system with `components` (copies of its own, in order) in their places."""
        where = self.components.index
        return dataclasses.replace(
            self,
            components=components,
            operator=components[where(self.operator)],
            traffic=components[where(self.traffic)],  # type: ignore[arg-type]  # a copy of it
            plant=components[where(self.plant)],
        )

    def replace(self, old: Component, new: Component) -> None:
        """Put `new` in the place (and the role) of `old`."""
        self.components[self.components.index(old)] = new
        if self.operator is old:
            self.operator = new
        if self.plant is old:
            self.plant = new


def site_of(config: RunConfig, scenario: Scenario | None = None) -> Site:
    """The floor and settings a run's components are built from."""
    scenario = scenario or load_scenario(config.scenario)
    if config.carriers is not None:
        scenario = dataclasses.replace(
            scenario, carriers=dataclasses.replace(scenario.carriers, count=config.carriers)
        )
    geometry = {ws.id: ws.geometry() for ws in scenario.workstations}
    site = Site(
        scenario=scenario,
        geometry=geometry,
        floor_map=scenario.floor_map(),
        parking=(),
        priority=config.priority,  # type: ignore[arg-type]  # checked by RunConfig.check
    )
    # The parking cells are the STAP layout's: off every entry, exit, queue point and the
    # start, on the 0.5 m grid (both planners park there).
    layout = layout_of(site)
    site.parking = tuple(layout.centre(c) for c in layout.parking)
    return site


def assemble(
    config: RunConfig,
    scenario: Scenario | None = None,
    *,
    recorded: Sequence[Event] | None = None,
    operator: Component | None = None,
    plant: Component | None = None,
) -> System:
    """The components of a run of `config`, ready to run from its start.

    `recorded` gives the live operator a counterfactual's inputs (the joins
    and faults of the parent run) in place of deciding them; `operator` and
    `plant` take the operator's and the simulator's places (a replay's
    feeds), and the simulated world is then not built.
    """
    site = site_of(config, scenario)
    chosen = strategy(config.strategy)
    scenario = site.scenario
    carriers = scenario.carriers.ids
    _check_faults(scenario, carriers, config.duration_s)
    if operator is None:
        operator = Operator(
            carriers,
            scenario.start,
            round(config.duration_s * _S),
            site.parking if chosen.rescues else (),
            recorded,
            # A counterfactual's faults are among the recorded inputs it replays.
            faults=scenario.faults if recorded is None else (),
        )
    traffic = chosen.traffic(site)
    plant = plant or _simulator(config, site, carriers)
    geometry = site.geometry
    stations = scenario.workstations
    components: list[Component] = [
        operator,
        SwarmManager(),
        TaskAllocator(),
        WorkstationAllocator(
            [
                Station(
                    ws.id, ws.type, ws.x, ws.y, ws.processing_s, len(geometry[ws.id].queue_points)
                )
                for ws in stations
            ],
            config.allocator,
        ),
        *([] if chosen.queue_points is None else [chosen.queue_points(site)]),
        Workstations(
            [
                StationSpec(
                    ws.id, ws.type, round(ws.processing_s * _S), geometry[ws.id].queue_points
                )
                for ws in stations
            ]
        ),
        Carriers({ws: StationPoses(g.processing, g.exit) for ws, g in geometry.items()}),
        traffic,
        plant,
    ]
    return System(components, config, chosen, site, operator, traffic, plant)


def _check_faults(scenario: Scenario, carriers: Sequence[str], duration_s: float) -> None:
    """ConfigError for a scheduled fault this run cannot have."""
    where = scenario.source.name if scenario.source else scenario.name
    for i, fault in enumerate(scenario.faults):
        if fault.carrier not in carriers:
            raise ConfigError(
                f"{where}: faults[{i}].carrier: {fault.carrier!r} is not one of this run's "
                f"{len(carriers)} carriers ({carriers[0]} .. {carriers[-1]})."
            )
        if fault.at_s >= duration_s:
            raise ConfigError(
                f"{where}: faults[{i}].at_s: {fault.at_s:g} s is not before the run's end, "
                f"{duration_s:g} s after the protocol's start."
            )


def _simulator(config: RunConfig, site: Site, carriers: Sequence[str]) -> Simulator:
    """The simulated floor and carriers."""
    omap = site.floor_map
    world = World(
        blocked=np.asarray(omap.data) != FREE,
        resolution=omap.resolution,
        origin=(omap.origin[0], omap.origin[1]),
        footprints=tuple((ws, np.asarray(g.footprint)) for ws, g in sorted(site.geometry.items())),
    )
    return Simulator(
        world,
        carriers,
        seed=config.seed,
        period_ns=config.period_ms * 1_000_000,
        plan_kinds=plan_kinds(),
    )
