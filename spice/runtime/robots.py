"""A run on real (or virtual) ROS 2 robots: the live system with the robots as its plant.

`run_robots` is `spice run --fleet ros2`: the same components as a simulated run
but for two, `RobotInputs` in the operator's place (the robots' poses, joins and
losses, the run's inputs) and `RobotPlant` in the simulator's (the controllers'
commands sent to the robots), paced in real time. The log's metadata says
`origin = live` and names the robots; `spice replay` of it feeds the logged
inputs back and re-derives every decision. Ctrl-C (or SIGTERM) ends the run at
the end of its period: the log is closed whole and every robot is sent zero.
"""

from __future__ import annotations

import contextlib
import os
import signal
from collections.abc import Callable, Iterator
from types import FrameType

import msgspec

from spice import __version__
from spice.errors import UsageError
from spice.events import RunEnded
from spice.kernel.config import RunConfig
from spice.kernel.loop import Loop, Pace
from spice.kernel.strategies import plan_kinds
from spice.log import LogWriter
from spice.robots.bridge import RobotBridge
from spice.robots.inputs import SOURCE, RobotInputs
from spice.robots.plant import RobotPlant
from spice.runtime.assemble import assemble, scenario_of, site_of, world_of
from spice.runtime.record import RunResult, record
from spice.runtime.simulation import run_header, run_metadata, scenario_records
from spice.scenario import load_scenario

__all__ = ["LIVE_INPUTS", "run_robots"]

#: The sources of a live run's inputs: the robots' messages, nothing else.
LIVE_INPUTS = (SOURCE,)
_S = 1_000_000_000


def run_robots(
    config: RunConfig,
    out: str | os.PathLike[str],
    bridge: RobotBridge,
    *,
    overwrite: bool = False,
    scene: bool = True,
    progress: Callable[[int, int], None] | None = None,
) -> RunResult:
    """Run the live system on `bridge`'s robots for `config.duration_s` of wall time."""
    config.check()
    if config.fleet != "ros2":
        raise UsageError(f"run_robots: config.fleet is {config.fleet!r}; expected 'ros2'")
    scenario = load_scenario(config.scenario)
    carriers = tuple(bridge.robots)
    site = site_of(config, scenario)
    if carriers != site.scenario.carriers.ids:
        raise UsageError(
            f"run_robots: the bridge drives carriers {', '.join(carriers)}; the run has "
            f"{', '.join(site.scenario.carriers.ids)}: expected the same, in order"
        )
    period_ns = config.period_ms * 1_000_000
    inputs = RobotInputs(bridge.poll, carriers)
    plant = RobotPlant(bridge, world_of(site), carriers, seed=config.seed, period_ns=period_ns,
                       plan_kinds=plan_kinds(), profile=site.profile)  # fmt: skip
    system = assemble(config, scenario, operator=inputs, plant=plant)
    header = run_header(config, scenario, len(carriers))
    metadata = msgspec.structs.replace(
        run_metadata(config, header, scenario.name),
        spice_version=__version__, origin="live", inputs=LIVE_INPUTS,
        robots=",".join(f"{cid}={robot}" for cid, robot in bridge.robots.items()),
    )  # fmt: skip
    end_ns = round(config.duration_s * _S)

    def run(log: LogWriter) -> int:
        loop = Loop(system.components, log.write, period_ns=period_ns, pace=Pace(realtime=True))
        loop.emit([header])
        report = None if progress is None else lambda t: progress(t, end_ns)
        with _stopping(loop) as why:
            loop.run(lambda: end_ns, progress=report)
        reason = "completed" if not why else "interrupted"
        loop.emit([RunEnded(t_ns=loop.now_ns, source="runtime", reason=reason,
                            detail=why[0] if why else f"{len(carriers)} robots")])  # fmt: skip
        return loop.now_ns

    try:
        return record(
            out, metadata, run, overwrite=overwrite, live=True,
            records=lambda: scenario_records(scenario), scene=scene,
            scenario=scenario_of(config, scenario),
        )  # fmt: skip
    finally:
        bridge.close()  # every robot a zero command, whatever happened


@contextlib.contextmanager
def _stopping(loop: Loop) -> Iterator[list[str]]:
    """Ctrl-C and SIGTERM stop `loop` at the end of its period (the list gets why)."""
    why: list[str] = []

    def stop(signum: int, frame: FrameType | None) -> None:
        why.append(signal.Signals(signum).name)
        loop.stopped = True

    before = {s: signal.signal(s, stop) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield why
    finally:
        for s, handler in before.items():
            signal.signal(s, handler)
