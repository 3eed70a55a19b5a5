"""The error taxonomy of report 5.2.2, detected from a run's log by written rules.

The testers noted collisions, deadlocks and bugs by hand. Here each category
is a rule over the events of the metrics window (see `spice.analysis.metrics`):

- **fatal collision**: a `Contact` between two carriers in which neither can
  move away (`a_can_escape` and `b_can_escape` both false).
- **small collision**: a `Contact` between two carriers in which one can.
- **system error**: a carrier entering ERROR (a goal not reached in time,
  dropped by its workstation), or a restart of its state manager
  (`FaultInjected` kind `reconnect`).
- The operator's rescues (`FaultInjected` kind `moved_clear`, what the
  testers did by hand) are classified by where the carrier was when it was
  lifted, its last pose before the lift:
  - **stuck in workstation**: its disc was within 5 cm of a workstation
    gantry other than the one that called it in;
  - otherwise, when it was in contact with another carrier: part of that
    collision, already counted (not counted again);
  - **deadlock (no collision)**: its last answer from the planner was to
    wait (`PlanFailed` reason `wait`), or another carrier stood within
    0.6 m of it;
  - **unable to move**: anything else (it had a path and room, and did not
    move).
- **straight-line planner**: a carrier arriving at a processing pose without
  having passed within 0.15 m of that workstation's entry since it was
  called in (it cut into the gantry instead of driving in straight); only
  for spatial planners, where the entry is a pose (STAP's lanes are cells).

Every category is reported for every strategy: a zero is a zero.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Iterable, Mapping

import numpy as np

from spice.events import (
    CarrierArrived,
    CarrierCalled,
    Contact,
    Event,
    FaultInjected,
    PlanEmitted,
    PlanFailed,
    Pose,
    RunStarted,
    StateChanged,
)
from spice.floor import Pose2D
from spice.sim.contacts import disc_hits_polygon

__all__ = ["CATEGORIES", "TOPICS", "classify_errors"]

CATEGORIES = (
    "straight-line planner",
    "stuck in workstation",
    "deadlock (no collision)",
    "fatal collision",
    "small collision",
    "system error",
    "unable to move",
)
TOPICS = tuple(
    cls.topic
    for cls in (
        RunStarted,
        Pose,
        Contact,
        FaultInjected,
        StateChanged,
        PlanEmitted,
        PlanFailed,
        CarrierCalled,
        CarrierArrived,
    )
)
_RADIUS = 0.22
_GANTRY_MARGIN = 0.05
_NEAR = 0.6
_ENTRY = 0.15


def classify_errors(
    events: Iterable[Event],
    window: tuple[int, int],
    gantries: Mapping[str, tuple[Pose2D, np.ndarray]],
) -> dict[str, int]:
    """Counts per category (`CATEGORIES`) of the events in `window` = (start_ns, end_ns).

    `gantries` maps workstation ids to (entry pose, 4 x 2 footprint corners).
    """
    start, end = window
    counts: Counter[str] = Counter({c: 0 for c in CATEGORIES})
    xy: dict[str, tuple[float, float]] = {}
    called: dict[str, str] = {}
    passed_entry: dict[str, bool] = {}
    waiting: set[str] = set()
    touching: set[frozenset[str]] = set()
    spatial = False
    for e in events:
        if e.t_ns > end:
            break
        inside = e.t_ns >= start
        if isinstance(e, RunStarted):
            spatial = e.strategy != "stap"
        elif isinstance(e, Pose) and e.source != "operator":
            xy[e.carrier] = (e.x, e.y)
            ws = called.get(e.carrier)
            if ws is not None and not passed_entry[e.carrier]:
                entry = gantries[ws][0]
                passed_entry[e.carrier] = math.hypot(e.x - entry.x, e.y - entry.y) <= _ENTRY
        elif isinstance(e, Contact) and e.b in xy:
            touching.add(frozenset((e.a, e.b)))
            if inside:
                both_stuck = not e.a_can_escape and not e.b_can_escape
                counts["fatal collision" if both_stuck else "small collision"] += 1
        elif isinstance(e, CarrierCalled):
            # A workstation the scenario does not know (an imported run's) has no entry to judge.
            called[e.carrier] = e.workstation
            passed_entry[e.carrier] = e.workstation not in gantries
        elif isinstance(e, CarrierArrived) and e.at == "processing":
            if inside and spatial and not passed_entry.get(e.carrier, True):
                counts["straight-line planner"] += 1
        elif isinstance(e, CarrierArrived) and e.at == "exit":
            called.pop(e.carrier, None)
        elif isinstance(e, PlanFailed):
            if e.reason == "wait":
                waiting.add(e.carrier)
        elif isinstance(e, PlanEmitted):
            waiting.discard(e.carrier)
        elif isinstance(e, StateChanged) and e.new == "ERROR" and e.old != "ERROR" and inside:
            counts["system error"] += 1
        elif isinstance(e, FaultInjected) and inside:
            if e.kind == "reconnect":
                counts["system error"] += 1
            elif e.kind == "moved_clear" and e.target in xy:
                category = _rescue(e.target, xy, called, waiting, touching, gantries)
                if category is not None:
                    counts[category] += 1
    return dict(counts)


def _rescue(
    carrier: str,
    xy: Mapping[str, tuple[float, float]],
    called: Mapping[str, str],
    waiting: set[str],
    touching: set[frozenset[str]],
    gantries: Mapping[str, tuple[Pose2D, np.ndarray]],
) -> str | None:
    x, y = xy[carrier]
    for ws, (_, corners) in sorted(gantries.items()):
        if ws != called.get(carrier) and disc_hits_polygon(x, y, _RADIUS + _GANTRY_MARGIN, corners):
            return "stuck in workstation"
    others = {c: p for c, p in xy.items() if c != carrier}
    limit = (2 * _RADIUS + 0.05) ** 2
    for other, (ox, oy) in others.items():
        in_contact = frozenset((carrier, other)) in touching
        if in_contact and (x - ox) ** 2 + (y - oy) ** 2 < limit:
            return None  # the collision it is part of is counted already
    near = any(math.hypot(x - ox, y - oy) < _NEAR for ox, oy in others.values())
    if carrier in waiting or near:
        return "deadlock (no collision)"
    return "unable to move"
