"""The whole system state at a time, from folding a run's log (`spice state`)."""

from __future__ import annotations

from pathlib import Path
from typing import Any, TypeVar

from spice.kernel.roles import Plant
from spice.production.carrier import Carriers
from spice.production.workstation import Workstations
from spice.runtime.assemble import System
from spice.runtime.recording import Recording, load_recording
from spice.runtime.resume import fold
from spice.runtime.snapshots import fold_from_snapshots, snapshots_of

__all__ = ["describe", "state_at", "system_state"]

_T = TypeVar("_T")


def state_at(log: Path, at_ns: int) -> dict[str, Any]:
    """`system_state` of the log at `at_ns`, from the nearest snapshot where there is one.

    The first seek in a log takes its snapshots (a fold to its end), later ones
    fold only from the snapshot before `at_ns` (see `spice.runtime.snapshots`).
    """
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
