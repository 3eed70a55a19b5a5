"""What a floor plot needs from a run log, read with as few topics as possible.

`read_traces` gives each carrier's poses over a time span as arrays;
`read_snapshot` the state of the floor at one instant: each carrier's pose,
the rest of its plan and its state, and each workstation's state. Nothing
here draws; `spice.report.floorplot` does.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt

from spice.errors import ConfigError, LogError
from spice.events import (
    Contact,
    GoalReached,
    PlanEmitted,
    PlanFailed,
    Pose,
    RunStarted,
    StateChanged,
    StepAdvanced,
)
from spice.kernel.strategies import plan_kinds
from spice.log import LogReader
from spice.scenario import Carriers, Scenario, load_scenario
from spice.scenario.embedded import scenario_path

__all__ = [
    "CarrierAt",
    "Snapshot",
    "Trace",
    "carrier_order",
    "read_contacts",
    "read_header",
    "read_snapshot",
    "read_traces",
    "resolve_scenario",
]

_S = 1_000_000_000
#: How far back a pose may lie and still place its carrier at an instant:
#: poses are logged at 10 Hz, so an older one means the carrier is gone.
_STALE_NS = 2 * _S
#: The trail drawn behind each carrier in a snapshot.
TRAIL_NS = 10 * _S


@dataclass(frozen=True, eq=False)
class Trace:
    """The poses of one carrier in log-time order (arrays of equal length)."""

    carrier: str
    t_ns: npt.NDArray[np.int64]
    x: npt.NDArray[np.float64]
    y: npt.NDArray[np.float64]
    theta: npt.NDArray[np.float64]

    def position_at(self, t_ns: int) -> tuple[float, float] | None:
        """Where the carrier was at `t_ns` (its last pose at or before), or None."""
        i = int(np.searchsorted(self.t_ns, t_ns, side="right")) - 1
        if i < 0:
            return None
        return float(self.x[i]), float(self.y[i])


@dataclass(frozen=True)
class CarrierAt:
    """One carrier at an instant: pose, state and the rest of its plan."""

    carrier: str
    x: float
    y: float
    theta: float
    state: str
    plan: tuple[tuple[float, float], ...]
    """Waypoints from the current step to the goal; empty without a plan in force."""


@dataclass(frozen=True)
class Snapshot:
    """The floor at `t_ns`: the carriers on it, their trails and the workstation states."""

    t_ns: int
    step: int
    carriers: tuple[CarrierAt, ...]
    trails: dict[str, Trace]
    stations: dict[str, str]


def read_header(log: LogReader) -> RunStarted | None:
    """The run's RunStarted event, or None if the log has none."""
    for event in log.events([RunStarted.topic]):
        assert isinstance(event, RunStarted)
        return event
    return None


def resolve_scenario(log: LogReader, header: RunStarted | None, given: str | None) -> Scenario:
    """The scenario of the run: `given`, else the one its RunStarted config names.

    A relative path in the config is tried from the working directory, then
    from the log's folder (where a campaign keeps its scenario files).
    """
    if given is not None:
        return load_scenario(given)
    if header is None:
        raise LogError(
            f"{log.path}: has no RunStarted event ({RunStarted.topic}), so the scenario is "
            "unknown; give it with --scenario NAME_OR_PATH."
        )
    name = _config_scenario(header)
    where: str | Path = scenario_path(name, log.metadata())  # a copy the log carries
    path = Path(where)
    if where == name and path.suffix == ".toml" and not path.is_absolute() and not path.exists():
        beside = log.path.parent / path
        if beside.exists():
            where = beside
    try:
        return load_scenario(where)
    except ConfigError as err:
        raise LogError(
            f"{log.path}: cannot load the run's scenario {name!r} ({err}); "
            "give it with --scenario NAME_OR_PATH."
        ) from err


def _config_scenario(header: RunStarted) -> str:
    """The `scenario` of the RunStarted config (its name field if the config lacks it)."""
    try:
        config = json.loads(header.config)
    except json.JSONDecodeError:
        config = {}
    value = config.get("scenario") if isinstance(config, dict) else None
    return value if isinstance(value, str) and value else header.scenario


def carrier_order(scenario: Scenario, header: RunStarted | None, seen: set[str]) -> list[str]:
    """Every carrier id in a stable order, so a carrier keeps its colour across plots."""
    count = header.carriers if header is not None else scenario.carriers.count
    ids = Carriers(count, scenario.carriers.prefix).ids
    return [*ids, *sorted(seen - set(ids))]


def read_traces(log: LogReader, start_ns: int | None, end_ns: int | None) -> dict[str, Trace]:
    """Each carrier's poses within [start_ns, end_ns), by carrier id."""
    rows: dict[str, list[tuple[int, float, float, float]]] = {}
    for event in log.events([Pose.topic], start_ns, end_ns):
        assert isinstance(event, Pose)
        rows.setdefault(event.carrier, []).append((event.t_ns, event.x, event.y, event.theta))
    traces = {}
    for carrier, points in rows.items():
        t, x, y, theta = (np.array(column) for column in zip(*points, strict=True))
        traces[carrier] = Trace(carrier, t.astype(np.int64), x, y, theta)
    return traces


def read_contacts(
    log: LogReader, traces: dict[str, Trace], start_ns: int | None, end_ns: int | None
) -> list[tuple[float, float]]:
    """Where carrier `a` of each Contact within the span was (from its trace)."""
    spots = []
    for event in log.events([Contact.topic], start_ns, end_ns):
        assert isinstance(event, Contact)
        trace = traces.get(event.a)
        spot = trace.position_at(event.t_ns) if trace is not None else None
        if spot is not None:
            spots.append(spot)
    return spots


def read_snapshot(log: LogReader, t_ns: int, stations: set[str]) -> Snapshot:
    """The floor at `t_ns`: only events at or before it are read."""
    end = t_ns + 1
    plans: dict[str, PlanEmitted] = {}
    states: dict[str, str] = {}
    step = 0
    topics = [PlanEmitted.topic, PlanFailed.topic, GoalReached.topic, StepAdvanced.topic]
    for event in log.events([*topics, StateChanged.topic], 0, end):
        if isinstance(event, PlanEmitted):
            plans[event.carrier] = event
        elif isinstance(event, PlanFailed | GoalReached):
            plans.pop(event.carrier, None)  # that plan is over
        elif isinstance(event, StepAdvanced):
            step = event.step
        elif isinstance(event, StateChanged):
            states[event.source] = event.new
    trails = read_traces(log, max(0, t_ns - TRAIL_NS), end)
    carriers = tuple(
        CarrierAt(
            c,
            float(trail.x[-1]),
            float(trail.y[-1]),
            float(trail.theta[-1]),
            states.get(c, ""),
            _rest_of_plan(plans.get(c), step),
        )
        for c, trail in sorted(trails.items())
        if trail.t_ns[-1] >= t_ns - _STALE_NS
    )
    station_states = {s: states.get(s, "") for s in stations}
    return Snapshot(t_ns, step, carriers, trails, station_states)


def _rest_of_plan(plan: PlanEmitted | None, step: int) -> tuple[tuple[float, float], ...]:
    """The plan's waypoints from the current step on (report 4.4.5: waypoint i is step start+i).

    Spatial planners' plans have no steps and are drawn whole.
    """
    if plan is None or not plan.waypoints:
        return ()
    stepped = plan_kinds().get(plan.planner) == "steps"
    first = step - plan.start_step if stepped else 0
    first = min(max(first, 0), len(plan.waypoints) - 1)
    return tuple((w.x, w.y) for w in plan.waypoints[first:])
