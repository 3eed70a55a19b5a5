"""The whole system state at a time, from folding a run's log (`spice state`)."""

from __future__ import annotations

from pathlib import Path
from typing import Any, TypeVar

from spice.kernel.roles import Plant
from spice.log import LogReader, read_events
from spice.production.carrier import Carriers
from spice.production.workstation import Workstations
from spice.runtime.assemble import System, assemble
from spice.runtime.real_fork import fork_loop, logged_fork, world_before
from spice.runtime.recorded_world import world_at
from spice.runtime.recording import Recording, load_recording
from spice.runtime.resume import fold
from spice.runtime.snapshots import fold_from_snapshots, snapshots_of

__all__ = ["describe", "real_fork_state", "state_at", "system_state"]

_T = TypeVar("_T")


def state_at(log: Path, at_ns: int) -> dict[str, Any]:
    """`system_state` of the log at `at_ns`, from the nearest snapshot where there is one.

    The first seek in a log takes its snapshots (a fold to its end), later ones
    fold only from the snapshot before `at_ns` (see `spice.runtime.snapshots`).
    An imported recording is folded as the real run it is
    (`spice.runtime.recorded_world`); a counterfactual forked from one, as that
    before its fork and as its seeded system after (`real_fork_state`).
    """
    with LogReader(log) as reader:
        run = reader.run_metadata()
    if run.run_origin(log) == "real":
        events = read_events(log)
        return world_at(events, at_ns).describe(run.run_id, at_ns)
    if run.fork_ns is not None and run.parent_origin == "real":
        return real_fork_state(load_recording(log), at_ns)
    header = load_recording(log, until_ns=1)  # the RunStarted alone: config and run id
    snapshots = snapshots_of(log, lambda: load_recording(log))
    system = None
    if snapshots is not None:
        system = fold_from_snapshots(log, header.config, snapshots, at_ns + 1)
    if system is None:
        system, _ = fold(load_recording(log, until_ns=at_ns + 1), at_ns + 1)
    return describe(system, header.header.run_id, at_ns)


def system_state(recording: Recording, at_ns: int) -> dict[str, Any]:
    """Carriers (pose, state, task, plan), workstations (state, queue points) at `at_ns`."""
    system, _ = fold(recording, at_ns + 1)
    return describe(system, recording.header.run_id, at_ns)


def real_fork_state(recording: Recording, at_ns: int) -> dict[str, Any]:
    """The state of a real run's counterfactual at `at_ns`: the recording's before the fork,
    the seeded system's fold after it."""
    events, fork = recording.events, logged_fork(recording)
    run_id = recording.header.run_id
    if at_ns < fork.fork_ns:
        history = events[1 : fork.index]
        world = world_before(history, at_ns, fork.calls_after, fork.renamed)
        return world.describe(run_id, at_ns)
    system = assemble(recording.config)
    loop = fork_loop(system, fork.seed(system, recording), lambda e: None)
    loop.projection.fold(e for e in events[fork.index :] if e.t_ns <= at_ns)
    return describe(system, run_id, at_ns)


def describe(system: System, run_id: str, at_ns: int) -> dict[str, Any]:
    """The state a run's folded system holds, as plain JSON-ready data."""
    carriers = _one(system, Carriers)
    stations = _one(system, Workstations)
    traffic, plant = system.traffic, system.plant
    out_carriers = {}
    for cid in sorted(carriers.carriers):
        c = carriers.carriers[cid]
        pose = plant.pose_of(cid) if isinstance(plant, Plant) else None
        out_carriers[cid] = {
            "state": c.state,
            "pose": None if pose is None else {"x": pose[0], "y": pose[1], "theta": pose[2]},
            "task": None
            if c.product is None
            else {"id": c.task_id, "variant": c.product.variant, "done": list(c.product.done)},
            "workstation": c.workstation,
            "goal": c.goal,
            "plan": traffic.plan_of(cid),
        }
    out_stations = {}
    for ws in sorted(stations.stations):
        s = stations.stations[ws]
        spec = stations.specs[ws]
        out_stations[ws] = {
            "state": s.state,
            "carrier": s.current,
            "queue": [
                {"slot": i, "carrier": who, "x": p.x, "y": p.y, "theta": p.theta}
                for i, (who, p) in enumerate(zip(s.slots, spec.queue_points, strict=True))
            ],
        }
    return {
        "run_id": run_id,
        "t_s": at_ns / 1e9,
        "stap_step": traffic.synchronised_step(),
        "carriers": out_carriers,
        "workstations": out_stations,
    }


def _one(system: System, kind: type[_T]) -> _T:
    return next(c for c in system.components if isinstance(c, kind))
