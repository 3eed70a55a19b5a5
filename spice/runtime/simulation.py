"""Assemble the live system for a scenario and run it, recording one MCAP log.

The components, in the order they tick and receive events: the operator
(switches carriers on), the swarm manager, the task allocator, the
workstation allocator, the workstations, the carriers, the traffic planner
and the simulator. Each control period (100 ms) the decisions of the earlier
ones are visible to the later ones; the simulator moves the carriers last.
"""

from __future__ import annotations

import dataclasses
import os
import platform
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import msgspec
import numpy as np

from spice import __version__
from spice.errors import ConfigError
from spice.events import Event, RunEnded, RunStarted, Version
from spice.floor import FREE
from spice.floor.costmap import build_costmap
from spice.log import LogWriter
from spice.production.carrier import Carriers, StationPoses
from spice.production.workstation import StationSpec, Workstations
from spice.runtime.choices import QUEUES, STRATEGIES
from spice.runtime.component import Component
from spice.runtime.config import RunConfig
from spice.runtime.loop import Loop, Pace
from spice.runtime.operator import Operator
from spice.scenario import Scenario, load_scenario
from spice.sim.simulator import Simulator, World
from spice.swarm import SwarmManager, TaskAllocator, WorkstationAllocator
from spice.swarm.allocators import Station
from spice.traffic.dynamic_queues import scenario_queue_floor
from spice.traffic.fpsp import FpspPlanner
from spice.traffic.fpsp_component import FpspTraffic
from spice.traffic.queue_component import DynamicQueues
from spice.traffic.stap_component import StapTraffic
from spice.traffic.stap_layout import stap_layout

__all__ = ["QUEUES", "STRATEGIES", "RunConfig", "RunResult", "build", "simulate"]

_S = 1_000_000_000
#: Sources whose events are the run's inputs (DESIGN.md: inputs and decisions).
INPUT_SOURCES = ("operator", "faults")


@dataclass(frozen=True)
class RunResult:
    """What a finished run wrote."""

    path: Path
    events: int
    end_ns: int
    wall_s: float


def build(
    config: RunConfig, scenario: Scenario, plant: Component | None = None
) -> tuple[list[Component], Operator]:
    """The components of a run, in tick order, and its operator (which sets the end).

    `plant` takes the simulator's place when given (a replay's feed of the
    simulator's recorded events), and the simulated world is not built.
    """
    if config.carriers is not None:
        scenario = dataclasses.replace(
            scenario, carriers=dataclasses.replace(scenario.carriers, count=config.carriers)
        )
    carriers = scenario.carriers.ids
    geometry = {ws.id: ws.geometry() for ws in scenario.workstations}
    omap = scenario.floor_map()
    layout = stap_layout(scenario)
    parking = tuple(layout.centre(c) for c in layout.parking)
    # The testers rescued stuck carriers by hand in the FPSP runs (report 5.2.2).
    rescue = parking if config.strategy.startswith("fpsp") else ()
    _check_faults(scenario, carriers, config.duration_s)
    operator = Operator(
        carriers, scenario.start, round(config.duration_s * _S), rescue, faults=scenario.faults
    )
    components: list[Component] = [
        operator,
        SwarmManager(),
        TaskAllocator(),
        WorkstationAllocator(
            [
                Station(
                    ws.id, ws.type, ws.x, ws.y, ws.processing_s, len(geometry[ws.id].queue_points)
                )
                for ws in scenario.workstations
            ],
            config.allocator,
        ),
        Workstations(
            [
                StationSpec(
                    ws.id, ws.type, round(ws.processing_s * _S), geometry[ws.id].queue_points
                )
                for ws in scenario.workstations
            ]
        ),
        Carriers({ws: StationPoses(g.processing, g.exit) for ws, g in geometry.items()}),
        _traffic(config, scenario, omap, geometry),
        plant or _simulator(config, omap, geometry, carriers),
    ]
    if config.strategy == "fpsp-dq":
        # Before the workstations, so a point handed out is where the field has put it.
        components.insert(4, DynamicQueues(scenario_queue_floor(scenario)))
    return components, operator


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


def _simulator(
    config: RunConfig, omap: Any, geometry: dict[str, Any], carriers: Sequence[str]
) -> Simulator:
    """The simulated floor and carriers."""
    world = World(
        blocked=np.asarray(omap.data) != FREE,
        resolution=omap.resolution,
        origin=(omap.origin[0], omap.origin[1]),
        footprints=tuple((ws, np.asarray(g.footprint)) for ws, g in sorted(geometry.items())),
    )
    return Simulator(world, carriers, seed=config.seed, period_ns=config.period_ms * 1_000_000)


def _traffic(
    config: RunConfig, scenario: Scenario, omap: Any, geometry: dict[str, Any]
) -> Component:
    """The traffic planner of the run's strategy."""
    layout = stap_layout(scenario)
    if config.strategy == "stap":
        return StapTraffic(layout)
    planner = FpspPlanner(build_costmap(omap, geometry.values()))
    parking = tuple(layout.centre(c) for c in layout.parking)
    return FpspTraffic(planner, geometry, parking, scheme=config.priority)  # type: ignore[arg-type]


def run_header(config: RunConfig, scenario: Scenario, carriers: int) -> RunStarted:
    """The first event of a run: its full configuration."""
    return RunStarted(
        t_ns=0,
        source="runtime",
        run_id=f"{scenario.name}-{config.strategy}-{carriers}-s{config.seed}",
        scenario=scenario.name,
        floor=str(scenario.floor),
        strategy=config.strategy,
        queues=config.queues,
        allocator=config.allocator,
        carriers=carriers,
        seed=config.seed,
        duration_ns=round(config.duration_s * _S),
        config=config.canonical(),
        versions=_versions(),
    )


def simulate(
    config: RunConfig,
    out: str | os.PathLike[str],
    *,
    overwrite: bool = False,
    realtime: bool = False,
    progress: Callable[[int, int], None] | None = None,
) -> RunResult:
    """Run the live system on the config's scenario and write its log to `out`."""
    config.check()
    scenario = load_scenario(config.scenario)
    components, operator = build(config, scenario)
    carriers = config.carriers or scenario.carriers.count
    header = run_header(config, scenario, carriers)
    metadata = {
        "run_id": header.run_id,
        "scenario": scenario.name,
        "strategy": config.strategy,
        "queues": config.queues,
        "allocator": config.allocator,
        "carriers": str(carriers),
        "seed": str(config.seed),
        "duration_s": repr(config.duration_s),
        "inputs": ",".join(INPUT_SOURCES),
        "config": config.canonical(),
        "spice_version": __version__,
        "created_at": datetime.now(UTC).isoformat(timespec="seconds"),  # wall clock
    }
    started = time.perf_counter()
    count = 0
    # Live, a chunk is finished every 1 s of run time (and 0.1 s of wall time), so a
    # crash loses at most that. As fast as possible, 10 s of run time pass in about
    # 10 ms, and fewer, larger chunks write, read and compress better.
    with LogWriter(
        out,
        overwrite=overwrite,
        metadata=metadata,
        flush_wall_s=0.1 if realtime else None,
        flush_run_ns=_S if realtime else 10 * _S,
    ) as log:

        def sink(event: Event) -> None:
            nonlocal count
            log.write(event)
            count += 1

        loop = Loop(components, sink, period_ns=config.period_ms * 1_000_000, pace=Pace(realtime))
        loop.emit([header])
        report = None if progress is None else lambda t: progress(t, operator.end_ns)
        loop.run(lambda: operator.end_ns, progress=report)
        loop.emit(
            [
                RunEnded(
                    t_ns=loop.now_ns,
                    source="runtime",
                    reason="completed",
                    detail=operator.summary(),
                )
            ]
        )
        wall = time.perf_counter() - started
        log.add_metadata("spice.run.end", {"wall_s": f"{wall:012.3f}"})  # wall clock, fixed width
    return RunResult(Path(out), count, loop.now_ns, wall)


def _versions() -> tuple[Version, ...]:
    import mcap

    return (
        Version(name="spice", version=__version__),
        Version(name="python", version=platform.python_version()),
        Version(name="numpy", version=np.__version__),
        Version(name="msgspec", version=msgspec.__version__),
        Version(name="mcap", version=getattr(mcap, "__version__", "unknown")),
    )
