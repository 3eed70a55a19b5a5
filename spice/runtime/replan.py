"""Counterfactual runs: keep a recorded run's inputs, swap a strategy (`spice replan`).

Everything external stays as recorded: the floor, the workstations, the
carriers and the times they were switched on, the faults, the noise seed (so
the order stream, task k being variant k mod 4, is the same). With a fork
time the recorded history up to it is kept verbatim and the swapped system,
with that history folded in, goes on from there; without one the swapped
system runs from the start. The new log's metadata names its parent, the
parent's decision digest, the fork time and what was swapped.

`replan_log` takes a log of any origin: an imported recording has no
simulator config to keep, and `spice.runtime.replan_real` derives one; a live
run's (`spice run --fleet ros2`) is re-run in the simulator from its start, with
the robots' joins and losses as its inputs (`simulated_inputs`).
"""

from __future__ import annotations

import dataclasses
import os

import msgspec

from spice.errors import UsageError
from spice.events import CarrierJoined, Event, FaultInjected, RunEnded
from spice.kernel.loop import Loop
from spice.log import LogReader, LogWriter
from spice.runtime.assemble import scenario_of
from spice.runtime.counterfactual import check_swap, child_id, with_parent
from spice.runtime.record import RunResult, record
from spice.runtime.recording import Recording, load_recording
from spice.runtime.replan_real import replan_imported
from spice.runtime.resume import counterfactual_system, later, resume
from spice.runtime.simulation import run_header, run_metadata, scenario_records
from spice.scenario import load_scenario

__all__ = ["replan", "replan_log", "simulated_inputs"]


def replan(
    recording: Recording,
    out: str | os.PathLike[str],
    *,
    swap: dict[str, str],
    from_s: float | None = None,
    overwrite: bool = False,
    scene: bool = True,
) -> RunResult:
    """Write the counterfactual of `recording` with the `swap`ped settings to `out`
    (with the viewer channels unless `scene` is False)."""
    check_swap(swap)
    parent = recording.config
    live = recording.run.run_origin(recording.path) == "live"
    changes: dict[str, object] = dict(swap)
    if live:
        if from_s is not None:
            raise UsageError(
                f"--from {from_s}: a live run's counterfactual starts at its beginning (the "
                "robots' run up to T cannot be re-derived in the simulator); leave out --from"
            )
        changes["fleet"] = "sim"  # the same robots' joins and losses, in the simulator
    if "strategy" in swap and "queues" not in swap:
        changes["queues"] = ""  # the new strategy's own queue points
    config = dataclasses.replace(parent, **changes)  # type: ignore[arg-type]
    config.check()
    ended = next((e for e in recording.events if isinstance(e, RunEnded)), None)
    end_ns = (ended or recording.events[-1]).t_ns
    fork_ns = 0 if from_s is None else round(from_s * 1e9)
    if not 0 <= fork_ns <= end_ns:
        raise UsageError(f"--from {from_s}: expected a time between 0 and {end_ns / 1e9:.1f} s")
    scenario = load_scenario(config.scenario)
    header = run_header(config, scenario, recording.header.carriers)
    header = msgspec.structs.replace(header, run_id=child_id(recording.header.run_id, swap, from_s))
    inputs = [
        e for e in recording.events[1:] if recording.is_input(e) and not isinstance(e, RunEnded)
    ]
    if live:
        inputs = simulated_inputs(inputs)
    metadata = with_parent(
        run_metadata(config, header, scenario.name),
        run=recording.header.run_id,
        digest=recording.digest,
        file=str(recording.path),
        swap=swap,
    )
    if from_s is not None:
        metadata = msgspec.structs.replace(
            metadata, fork_ns=fork_ns, parent_config=parent.canonical()
        )
    # On the parent's clock: a fork lines up with the run it came from in a viewer.
    metadata = msgspec.structs.replace(metadata, clock_origin_ns=recording.run.clock_origin_ns)
    history: list[Event] = [header] + [e for e in recording.events[1:] if e.t_ns < fork_ns]

    def run(log: LogWriter) -> int:
        if from_s is None:
            system = counterfactual_system(config, inputs)
            loop = Loop(system.components, log.write, period_ns=config.period_ms * 1_000_000)
            loop.emit([header])
        else:
            log.write_all(history)
            system = counterfactual_system(config, later(inputs, history[-1].t_ns))
            loop = resume(system, history, log.write)
        loop.run(lambda: end_ns)
        loop.emit(
            [RunEnded(t_ns=loop.now_ns, source="runtime", reason="completed", detail="replan")]
        )
        return loop.now_ns

    return record(
        out, metadata, run, overwrite=overwrite, chunk_s=1,
        records=lambda: scenario_records(scenario), scene=scene,
        scenario=scenario_of(config, scenario),
    )  # fmt: skip


def simulated_inputs(events: list[Event]) -> list[Event]:
    """A live run's inputs as a simulated run's: each robot's join (where it stood, when)
    from the operator, each loss and return as a fault; the poses are left to the
    simulator, which makes its own."""
    out: list[Event] = []
    for e in events:
        if isinstance(e, CarrierJoined):
            out.append(msgspec.structs.replace(e, source="operator"))
        elif isinstance(e, FaultInjected):
            out.append(msgspec.structs.replace(e, source="faults"))
    return out


def replan_log(
    path: str | os.PathLike[str],
    out: str | os.PathLike[str],
    *,
    swap: dict[str, str],
    from_s: float | None = None,
    seed: int | None = None,
    overwrite: bool = False,
    scene: bool = True,
) -> RunResult:
    """`spice replan`: the counterfactual of the log at `path`, a simulated or an imported run.

    `seed` is the simulator's seed of a real run's counterfactual; a simulated run's keeps
    the seed it was recorded with (its noise and order stream are its inputs)."""
    with LogReader(path) as log:
        origin = log.run_metadata().run_origin(path)
    if origin in ("sim", "live"):
        if seed is not None:
            raise UsageError(
                f"--seed {seed}: {path} is a {origin} run; its counterfactual keeps the seed it "
                "was recorded with"
            )
        return replan(
            load_recording(path), out, swap=swap, from_s=from_s, overwrite=overwrite, scene=scene
        )
    return replan_imported(
        path, out, swap=swap, from_s=from_s, seed=seed, overwrite=overwrite, scene=scene
    )
