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
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from spice.errors import ConfigError
from spice.events import Event
from spice.fleets.obstacles import Obstacles, World
from spice.fleets.operator import Operator
from spice.fleets.simulator import Simulator
from spice.floor import FREE, WorkstationGeometry, disc_hits_polygon
from spice.kernel.component import Component
from spice.kernel.config import RunConfig
from spice.kernel.roles import Traffic
from spice.kernel.strategies import Site, Strategy, plan_kinds, strategy
from spice.production.carrier import Carriers, StationPoses
from spice.production.orders import OrderStream
from spice.production.workstation import StationSpec, Workstations
from spice.scenario import Scenario, load_scenario
from spice.sim.localisation import Localiser
from spice.swarm import SwarmManager, TaskAllocator, WorkstationAllocator
from spice.swarm.allocators import Station
from spice.traffic.stap import stap_layout
from spice.traffic.stap.strategy import layout_of

__all__ = [
    "System",
    "assemble",
    "layout_turned",
    "obstacles_of",
    "scenario_of",
    "site_of",
    "world_of",
]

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


def scenario_of(config: RunConfig, scenario: Scenario | None = None) -> Scenario:
    """The scenario as a run of `config` has it: its carrier count, and its layout.

    With the profile's `stap_layout_turned` a run of a path planner stands on the
    scenario's `original_layout` (the lab's FPSP tests; report 5.3).
    """
    scenario = scenario or load_scenario(config.scenario)
    if config.carriers is not None:
        scenario = dataclasses.replace(
            scenario, carriers=dataclasses.replace(scenario.carriers, count=config.carriers)
        )
    if layout_turned(config):
        scenario = scenario.with_original_layout()
    return scenario


def layout_turned(config: RunConfig) -> bool:
    """Whether a run of `config` stands on its scenario's original layout (report 5.3):
    the profile's `stap_layout_turned` and a strategy whose plans are paths."""
    turned = config.run_profile().defects.stap_layout_turned
    return turned and not strategy(config.strategy).stepped


def site_of(config: RunConfig, scenario: Scenario | None = None) -> Site:
    """The floor and settings a run's components are built from."""
    given = scenario or load_scenario(config.scenario)
    scenario = scenario_of(config, given)
    geometry = {ws.id: ws.geometry() for ws in scenario.workstations}
    site = Site(
        scenario=scenario,
        geometry=geometry,
        floor_map=scenario.floor_map(),
        parking=(),
        priority=config.priority,  # type: ignore[arg-type]  # checked by RunConfig.check
        profile=config.run_profile(),
        seed=config.seed,
    )
    if site.profile.localisation.drifts:
        period_ns = config.period_ms * 1_000_000
        site.localiser = Localiser(
            config.seed, scenario.carriers.ids, site.profile.localisation, period_ns
        )
    # The parking cells are the STAP layout's: off every entry, exit, queue point and the
    # start, on the 0.5 m grid (both planners park there).
    if scenario.workstations == given.workstations:
        layout = layout_of(site)
        site.parking = tuple(layout.centre(c) for c in layout.parking)
    else:  # the original layout, which is not on STAP's cells: its spots clear of it
        layout = stap_layout(dataclasses.replace(given, carriers=scenario.carriers))
        site.parking = _clear_of(tuple(layout.centre(c) for c in layout.parking), geometry)
    room = layout.token_grid.free_count
    if scenario.starts and scenario.carriers.count > len(scenario.starts):
        where = scenario.source.name if scenario.source else scenario.name
        most = len(scenario.starts)
        raise ConfigError(
            f"--carriers {scenario.carriers.count}: the {where} floor holds at most {most} "
            f"carriers (one per start pose); expected 1 to {most}"
        )
    if scenario.carriers.count > room:
        where = scenario.source.name if scenario.source else scenario.name
        raise ConfigError(
            f"--carriers {scenario.carriers.count}: the {where} floor holds at most {room} "
            f"carriers (one per free 0.5 m cell); expected 1 to {room}"
        )
    return site


def _clear_of(
    spots: tuple[tuple[float, float], ...], geometry: Mapping[str, WorkstationGeometry]
) -> tuple[tuple[float, float], ...]:
    """The spots 0.5 m or more from every pose of the workstations and off their footprints."""
    poses = [
        (p.x, p.y)
        for g in geometry.values()
        for p in (g.entry, g.processing, g.exit, *g.queue_points)
    ]
    return tuple(
        s
        for s in spots
        if all(math.hypot(s[0] - x, s[1] - y) >= 0.5 for x, y in poses)
        and not any(disc_hits_polygon(s[0], s[1], 0.25, g.footprint) for g in geometry.values())
    )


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
    profile = site.profile
    chosen = strategy(config.strategy)
    scenario = site.scenario
    carriers = scenario.carriers.ids
    where = scenario.source.name if scenario.source else scenario.name
    _check_faults(scenario, carriers, config.duration_s)
    if operator is None:
        operator = Operator(
            carriers,
            scenario.start_poses(),
            round(config.duration_s * _S),
            site.parking if chosen.rescues else (),
            recorded,
            # A counterfactual's faults are among the recorded inputs it replays.
            faults=scenario.faults if recorded is None else (),
            stuck_ns=round(profile.operator.stuck_s * _S),
            rescue_delay_ns=round(
                (profile.operator.notice_s + profile.operator.walk_s + profile.operator.move_s) * _S
            ),
            join_delay_ns=round(profile.spread.start_delay_s * _S),
            seed=config.seed,
        )
    traffic = chosen.traffic(site)
    plant = plant or _simulator(config, site, carriers)
    geometry = site.geometry
    stations = scenario.workstations
    components: list[Component] = [
        operator,
        SwarmManager(),
        TaskAllocator(
            fourth_ends_early=profile.defects.fourth_variant_three_steps,
            orders=None if scenario.orders is None else OrderStream.of(scenario.orders, where),
            seed=config.seed,
            period_ns=config.period_ms * 1_000_000,
            # A robot lost in a live run leaves an order someone must still make.
            redo_lost=config.redo_lost,
        ),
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
            ],
            jitter_ns=round(profile.spread.processing_jitter_s * _S),
            seed=config.seed,
        ),
        Carriers(
            {ws: StationPoses(g.processing, g.exit) for ws, g in geometry.items()},
            seen=site.localiser,
            ready_on_point=profile.defects.stap_ready_at_queue_point and chosen.stepped,
        ),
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


def obstacles_of(config: RunConfig, site: Site) -> Obstacles:
    """The walls and gantries as the simulator of a run of `config` on `site` meets them."""
    return _simulator(config, site, ()).obstacles


def world_of(site: Site) -> World:
    """The floor's walls and the workstations' gantries, as the plant sees them."""
    omap = site.floor_map
    return World(
        blocked=np.asarray(omap.data) != FREE,
        resolution=omap.resolution,
        origin=(omap.origin[0], omap.origin[1]),
        footprints=tuple((ws, np.asarray(g.footprint)) for ws, g in sorted(site.geometry.items())),
    )


def _simulator(config: RunConfig, site: Site, carriers: Sequence[str]) -> Simulator:
    """The simulated floor and carriers."""
    return Simulator(
        world_of(site),
        carriers,
        seed=config.seed,
        period_ns=config.period_ms * 1_000_000,
        plan_kinds=plan_kinds(),
        profile=site.profile,
        localiser=site.localiser,
    )
