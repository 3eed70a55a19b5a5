"""The whole system state at a time, from folding a run's log (`spice state`)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from spice.production.carrier import Carriers
from spice.production.workstation import Workstations
from spice.runtime.component import Component
from spice.runtime.replay import Recording, fold, load_recording
from spice.runtime.snapshots import fold_from_snapshots, snapshots_of
from spice.sim.simulator import Simulator
from spice.traffic.fpsp_component import FpspTraffic
from spice.traffic.stap_component import StapTraffic

__all__ = ["state_at", "system_state"]


def _one(components: list[Component], kind: Any) -> Any:
    return next(c for c in components if isinstance(c, kind))


def state_at(log: Path, at_ns: int) -> dict[str, Any]:
    """`system_state` of the log at `at_ns`, from the nearest snapshot where there is one.

    The first seek in a log takes its snapshots (a fold to its end), later ones
    fold only from the snapshot before `at_ns` (see `spice.runtime.snapshots`).
    """
    header = load_recording(log, until_ns=1)  # the RunStarted alone: config and run id
    snapshots = snapshots_of(log, lambda: load_recording(log))
    components = None
    if snapshots is not None:
        components = fold_from_snapshots(log, header.config, snapshots, at_ns + 1)
    if components is None:
        components, _ = fold(load_recording(log, until_ns=at_ns + 1), at_ns + 1)
    return describe(components, header.header.run_id, at_ns)


def system_state(recording: Recording, at_ns: int) -> dict[str, Any]:
    """Carriers (pose, state, task, plan), workstations (state, queue points) at `at_ns`."""
    components, _ = fold(recording, at_ns + 1)
    return describe(components, recording.header.run_id, at_ns)


def describe(components: list[Component], run_id: str, at_ns: int) -> dict[str, Any]:
    """The state a run's folded components hold, as plain JSON-ready data."""
    carriers: Carriers = _one(components, Carriers)
    stations: Workstations = _one(components, Workstations)
    traffic = _one(components, StapTraffic | FpspTraffic)
    sim: Simulator = _one(components, Simulator)
    out_carriers = {}
    for cid in sorted(carriers.carriers):
        c = carriers.carriers[cid]
        body = sim.bodies.get(cid)
        out_carriers[cid] = {
            "state": c.state,
            "pose": None if body is None else {"x": body.x, "y": body.y, "theta": body.theta},
            "task": None
            if c.product is None
            else {"id": c.task_id, "variant": c.product.variant, "done": list(c.product.done)},
            "workstation": c.workstation,
            "goal": c.goal,
            "plan": _plan(traffic, cid),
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
        "stap_step": getattr(traffic, "step", None),
        "carriers": out_carriers,
        "workstations": out_stations,
    }


def _plan(traffic: StapTraffic | FpspTraffic, cid: str) -> dict[str, Any] | None:
    """The carrier's plan from now on: STAP cells from the current step, or the path left."""
    if isinstance(traffic, FpspTraffic):
        if cid not in traffic.paths:
            return None
        return {"planner": "fpsp", "waypoints": [list(p) for p in traffic.remaining(cid)]}
    plan = traffic.plans.get(cid)
    if plan is None:
        return None
    first = min(max(traffic.step, plan.t0), plan.t_end)
    return {
        "planner": "stap",
        "from_step": traffic.step,
        "waypoints": [
            list(traffic.layout.centre(plan.cell_at(t))) for t in range(first, plan.t_end + 1)
        ],
    }
