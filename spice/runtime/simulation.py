"""Simulate a scenario: assemble the live system, run it and record its log.

`simulate(config, out)` is `spice run`: the operator switches the carriers
on, the protocol's duration runs from when the last one is on, and every
event goes to one MCAP log (`spice.runtime.record`).
"""

from __future__ import annotations

import os
import platform
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

import msgspec
import numpy as np

from spice import __version__
from spice.events import RunEnded, RunStarted, Version
from spice.fleets.operator import Operator
from spice.kernel.config import RunConfig
from spice.kernel.loop import Loop, Pace
from spice.log import LogWriter, RunMetadata
from spice.log.clock import run_start
from spice.runtime.assemble import assemble, scenario_of
from spice.runtime.record import RunResult, record
from spice.scenario import Scenario, load_scenario
from spice.scenario.embedded import RECORD, embed

if TYPE_CHECKING:
    from spice.live import LiveServer

__all__ = [
    "INPUT_SOURCES",
    "RunResult",
    "run_header",
    "run_id",
    "run_metadata",
    "scenario_records",
    "simulate",
]

_S = 1_000_000_000
#: Sources whose events are the run's inputs (DESIGN.md: inputs and decisions).
INPUT_SOURCES = ("operator", "faults")


def run_id(config: RunConfig, scenario: Scenario, carriers: int) -> str:
    """A run's id: scenario, strategy, carriers and seed, then each setting that differs
    from its default (`-q` queues, `-a` allocator, `-p` priority, `-d` duration, `-t`
    period, the profile's name), so runs that differ in anything but their log's name
    never share one (`spice ingest` keeps one run per id)."""
    default = RunConfig(strategy=config.strategy)
    parts = [f"{scenario.name}-{config.strategy}-{carriers}-s{config.seed}"]
    if config.queues != default.queues:
        parts.append(f"q{config.queues}")
    if config.allocator != default.allocator:
        parts.append(f"a{config.allocator}")
    if config.priority != default.priority:
        parts.append(f"p{config.priority}")
    if config.duration_s != default.duration_s:
        parts.append(f"d{config.duration_s:g}")
    if config.period_ms != default.period_ms:
        parts.append(f"t{config.period_ms}")
    if config.profile != default.profile:
        parts.append(Path(config.profile).stem)
    return "-".join(parts)


def run_header(config: RunConfig, scenario: Scenario, carriers: int) -> RunStarted:
    """The first event of a run: its full configuration."""
    return RunStarted(
        t_ns=0,
        source="runtime",
        run_id=run_id(config, scenario, carriers),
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


def run_metadata(config: RunConfig, header: RunStarted, scenario: str) -> RunMetadata:
    """The `spice.run` record of a simulated run (a counterfactual adds its parent)."""
    profile = config.run_profile()
    created_at, origin_ns = run_start()  # wall clock (or SOURCE_DATE_EPOCH)
    return RunMetadata(
        run_id=header.run_id,
        scenario=scenario,
        strategy=config.strategy,
        queues=config.queues,
        allocator=config.allocator,
        carriers=header.carriers,
        seed=config.seed,
        duration_s=config.duration_s,
        inputs=INPUT_SOURCES,
        config=config.canonical(),
        profile=profile.name,
        profile_params=profile.canonical(),
        created_at=created_at,
        clock_origin_ns=origin_ns,
    )


def simulate(
    config: RunConfig,
    out: str | os.PathLike[str],
    *,
    overwrite: bool = False,
    realtime: bool = False,
    progress: Callable[[int, int], None] | None = None,
    scene: bool = True,
    serve: LiveServer | None = None,
) -> RunResult:
    """Run the live system on the config's scenario and write its log to `out`
    (with the viewer channels of `spice.scene` unless `scene` is False); `serve`
    also sends the run to a live server as it happens (`spice run --live`)."""
    config.check()
    scenario = load_scenario(config.scenario)
    system = assemble(config, scenario)
    operator = system.operator
    assert isinstance(operator, Operator)
    carriers = config.carriers or scenario.carriers.count
    header = run_header(config, scenario, carriers)
    metadata = msgspec.structs.replace(
        run_metadata(config, header, scenario.name), spice_version=__version__
    )

    def run(log: LogWriter) -> int:
        period_ns = config.period_ms * 1_000_000
        loop = Loop(system.components, log.write, period_ns=period_ns, pace=Pace(realtime))
        loop.emit([header])
        report = None if progress is None else lambda t: progress(t, operator.end_ns)
        loop.run(lambda: operator.end_ns, progress=report)
        ended = RunEnded(
            t_ns=loop.now_ns, source="runtime", reason="completed", detail=operator.summary()
        )
        loop.emit([ended])
        return loop.now_ns

    return record(
        out, metadata, run, overwrite=overwrite, live=realtime,
        records=lambda: scenario_records(scenario), scene=scene,
        scenario=scenario_of(config, scenario), serve=serve,
    )  # fmt: skip


def scenario_records(scenario: Scenario) -> dict[str, dict[str, str]]:
    """The metadata records that carry a scenario file's run's scenario in its log."""
    embedded = embed(scenario)
    return {} if embedded is None else {RECORD: embedded}


def _versions() -> tuple[Version, ...]:
    import mcap

    return (
        Version(name="spice", version=__version__),
        Version(name="python", version=platform.python_version()),
        Version(name="numpy", version=np.__version__),
        Version(name="msgspec", version=msgspec.__version__),
        Version(name="mcap", version=getattr(mcap, "__version__", "unknown")),
    )
