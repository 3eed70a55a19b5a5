"""Counterfactuals of imported recordings: a real run re-run in the simulator.

An imported run (`spice import`) has no simulator config of its own, so what
a simulated run needs is derived from its events: the floor is the lab's,
the carriers and their joins come from their first state transitions
(`derive_joins`; a join waits while its spot is taken, `RecordedJoins`), the
end is the recording's. The order stream cannot be
recovered (`TaskData` names no product variant), so the simulator's
allocator hands out its own, the next of the four variants every 10 s, as
the lab's allocator did; the testers' hand interventions were not recorded,
so no faults are fed, and in FPSP runs the new run's operator rescues. The
new log's metadata names its parent (the imported run), what was derived and
what was swapped.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import os
import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import msgspec

from spice.errors import LogError, UsageError
from spice.events import (
    CarrierJoined,
    Event,
    FaultInjected,
    Pose,
    RecordedTransition,
    Registered,
    RunEnded,
    RunStarted,
    StateChanged,
)
from spice.fleets.operator import CLEAR_DISTANCE, Operator
from spice.kernel.component import Emitted, applies
from spice.kernel.config import RunConfig
from spice.kernel.loop import Loop
from spice.kernel.strategies import strategy_names
from spice.log import LogReader, LogWriter
from spice.runtime.assemble import System, assemble, obstacles_of, scenario_of
from spice.runtime.counterfactual import check_swap, child_id, with_parent
from spice.runtime.real_fork import (
    MOVED,
    Seed,
    first_calls,
    fork_index,
    fork_loop,
    prepare_fork,
)
from spice.runtime.real_poses import PoseFitter
from spice.runtime.record import RunResult, record
from spice.runtime.recorded_world import world_at
from spice.runtime.simulation import run_header, run_metadata
from spice.scenario import Carriers, Scenario, load_scenario

__all__ = ["Join", "RecordedJoins", "derive_joins", "replan_imported"]

#: The floor a real PolyBot run was recorded on.
FLOOR = "lab"
_CARRIER_ROBOT = 5  # spice_msgs/msg/RobotType.CARRIER_ROBOT
_WORKSTATION_ONLY = frozenset({"READY_FOR_ROBOT", "ROBOT_ENTERING", "ROBOT_EXITING"})
_FROM = {True: "recorded", False: "start"}


@dataclass(frozen=True)
class Join:
    """A real carrier switched on: when (run clock, on a control period) and where."""

    carrier: str
    """Its id in the simulated run (the recorded one, unless `spice.runtime.replan` renamed it)."""
    recorded: str
    t_ns: int
    pose: tuple[float, float, float]
    pose_from: str
    """`recorded` (its pose at the join, on the floor) or `start` (the scenario's start pose)."""
    moved: str = ""
    """Why and where the pose was moved to fit the strategy (`spice.runtime.real_poses`)."""


def derive_joins(
    events: Sequence[Event], scenario: Scenario, period_ns: int
) -> tuple[tuple[Join, ...], int]:
    """The carriers of an imported run, each joined at its first state transition, and the
    size of the carrier id space the simulated run needs.

    Carriers are the agents that report transitions as CARRIER_ROBOT (or, without
    recorded transitions, report no workstation state) and the carriers of poses; one
    without transitions joins at its first pose. Times are rounded up to a control
    period. Ids of the scenario's form (`polybot03`) are kept, with room for the
    largest; others are renamed `polybot01`, ... in sorted order.
    """
    workstations: set[str] = set()
    carriers: set[str] = set()
    first: dict[str, int] = {}
    for e in events:
        if isinstance(e, RecordedTransition):
            (carriers if e.robot_type == _CARRIER_ROBOT else workstations).add(e.agent)
        elif isinstance(e, StateChanged) and {e.old, e.new} & _WORKSTATION_ONLY:
            workstations.add(e.source)
        elif isinstance(e, Registered):
            (carriers if e.kind == "carrier" else workstations).add(e.agent)
    for e in events:
        if isinstance(e, StateChanged) and e.source not in workstations:
            carriers.add(e.source)
            first.setdefault(e.source, e.t_ns)
        elif isinstance(e, Pose) and e.carrier not in workstations:
            carriers.add(e.carrier)
    for e in events:  # poses in a second pass: a transition, even a later one, decides
        if isinstance(e, Pose) and e.carrier not in first:
            first[e.carrier] = e.t_ns
    recorded = sorted(carriers, key=lambda c: (first.get(c, 0), c))
    names, space = _carrier_ids(sorted(carriers), scenario)
    omap = scenario.floor_map()
    joins = []
    for c in recorded:
        t = -(-first.get(c, 0) // period_ns) * period_ns
        pose = _pose_at(events, c, first.get(c, 0))
        free = pose is not None and bool(omap.is_free(pose[0], pose[1]))
        start = (scenario.start.x, scenario.start.y, scenario.start.theta)
        joins.append(Join(names[c], c, t, pose if free and pose else start, _FROM[free]))
    return tuple(joins), space


class RecordedJoins(Operator):
    """The operator of a real run's counterfactual: each carrier on at its recorded join.

    A simulated world cannot hold two carriers on one spot, and the new
    strategy may not have cleared the spot by then: a join waits, as the test
    protocol's do (report 5.1.1), until the carrier before it has registered
    and no carrier is within `CLEAR_DISTANCE` of its pose. The rescues of FPSP
    runs are those of `built`, the operator `assemble` made for the run's config.
    """

    def __init__(self, joins: Sequence[Join], built: Operator) -> None:
        carriers = tuple(j.carrier for j in joins)
        super().__init__(carriers, built.starts[0], built.duration_ns, built.rescue)
        self.planned = sorted(joins, key=lambda j: (j.t_ns, j.carrier))
        self.joined_at: dict[str, int] = {}

    @applies
    def _joined_at(self, event: CarrierJoined) -> None:
        self.joined_at[event.carrier] = event.t_ns

    def _join(self, t_ns: int) -> Emitted:
        due = next((j for j in self.planned if j.carrier not in self.joined_at), None)
        if due is None or due.t_ns > t_ns:
            return ()
        if self.joined and self.states[self.joined[-1]] == "STARTUP":
            return ()
        x, y, theta = due.pose
        if any(math.hypot(x - ox, y - oy) < CLEAR_DISTANCE for ox, oy in self.xy.values()):
            return ()
        joined = CarrierJoined(t_ns=t_ns, source=self.name, carrier=due.carrier, x=x, y=y,
                               theta=theta)  # fmt: skip
        if not due.moved:
            return (joined,)
        moved = FaultInjected(t_ns=t_ns, source=self.name, target=due.carrier, kind=MOVED,
                              detail=due.moved)  # fmt: skip
        return (moved, joined)

    def notes(self) -> dict[str, str]:
        """How late each carrier joined against its recording (s), and who never did."""
        late = {j.carrier: (self.joined_at[j.carrier] - j.t_ns) / 1e9
                for j in self.planned if j.carrier in self.joined_at}  # fmt: skip
        missing = [j.carrier for j in self.planned if j.carrier not in self.joined_at]
        return {"join_delay_s": json.dumps(late, sort_keys=True), "not_joined": ",".join(missing)}


def replan_imported(
    path: str | os.PathLike[str],
    out: str | os.PathLike[str],
    *,
    swap: dict[str, str],
    from_s: float | None = None,
    seed: int | None = None,
    overwrite: bool = False,
    scene: bool = True,
) -> RunResult:
    """Re-run an imported recording in the simulator with the `swap`ped settings (a strategy
    is required: the recording has none to keep), from its start or forked at `from_s`
    (`spice.runtime.real_fork`), with the simulator's `seed`; see the module docstring."""
    if "strategy" not in swap:
        raise UsageError(
            f"{path} is an imported recording: it has no simulator strategy to keep; "
            f"give --strategy ({', '.join(strategy_names())})"
        )
    check_swap(swap)
    with LogReader(path) as log:
        events = tuple(log.events())
        meta = log.run_metadata()
    scenario = load_scenario(FLOOR)
    joins, config, end_ns = _derive(path, events, scenario, swap, seed)
    fork_ns = None if from_s is None else round(from_s * 1e9)
    if fork_ns is not None and not 0 < fork_ns < end_ns:
        raise UsageError(
            f"--from {from_s:g}: expected a time after 0 and before the recording's end, "
            f"{end_ns / 1e9:.1f} s"
        )
    parent_id = meta.run_id or next(
        (e.run_id for e in events if isinstance(e, RunStarted)), Path(path).stem
    )
    header = run_header(config, scenario, len(joins))
    header = msgspec.structs.replace(header, run_id=child_id(parent_id, swap, from_s, seed))
    system = assemble(config, scenario)
    joins = fit_joins(joins, system)
    built = system.operator
    assert isinstance(built, Operator)
    history: list[Event] = []
    fork: Seed | None = None
    if fork_ns is not None:
        k = fork_index(events, fork_ns)
        history = [header, *events[1:k]]
        on = {c for c, w in world_at(events[:k], fork_ns - 1).carriers.items() if w.pose}
        renamed = {j.recorded: j.carrier for j in joins}
        joins = tuple(j for j in joins if j.recorded not in on)
        operator = RecordedJoins(joins, built)
        system.replace(built, operator)
        calls = first_calls(events, fork_ns)
        fork = prepare_fork(system, events[1:k], fork_ns, calls, renamed, f"{path}: ")
    else:
        operator = RecordedJoins(joins, built)
        system.replace(built, operator)
    derived: dict[str, Any] = {
        "floor": FLOOR,
        "joins": {
            j.carrier: {
                "recorded_as": j.recorded,
                "t_s": j.t_ns / 1e9,
                "pose": j.pose_from,
                "moved": j.moved or None,
            }
            for j in joins
        },
        "end_s": end_ns / 1e9,
        "seed": config.seed,
        "orders": "the simulator's (variant k mod 4): TaskData names no product variant",
        "faults": "none: the testers' interventions are not in the recording",
    }
    if fork is not None:
        derived["fork"] = fork.notes
        derived["calls_after_fork"] = {c: list(call) for c, call in calls.items()}
        derived["renamed"] = {r: c for r, c in sorted(renamed.items()) if r != c}
    with open(path, "rb") as f:
        digest = hashlib.file_digest(f, "sha256").hexdigest()
    metadata = with_parent(
        run_metadata(config, header, scenario.name),
        run=parent_id,
        digest=digest,
        file=str(path),
        swap=swap,
        origin="real",
        derived=json.dumps(derived, sort_keys=True),
    )
    if fork_ns is not None:
        metadata = msgspec.structs.replace(
            metadata, fork_ns=fork_ns, parent_config=meta.config or _config_of(events[0])
        )
    # On the parent's clock: a fork lines up with the run it came from in a viewer.
    metadata = msgspec.structs.replace(
        metadata, clock_origin_ns=meta.clock_origin_ns or meta.t0_unix_ns
    )

    def run(log: LogWriter) -> int:
        period_ns = config.period_ms * 1_000_000
        if fork is None:
            loop = Loop(system.components, log.write, period_ns=period_ns)
            loop.emit([header])
        else:
            log.write_all(history)
            loop = fork_loop(system, fork, log.write)
        loop.run(lambda: end_ns)
        loop.emit(
            [RunEnded(t_ns=loop.now_ns, source="runtime", reason="completed", detail="replan")]
        )
        return loop.now_ns

    return record(
        out,
        metadata,
        run,
        overwrite=overwrite,
        chunk_s=1,
        records=lambda: {"spice.replan": operator.notes()},
        scene=scene,
        scenario=scenario_of(config, scenario),
    )


def fit_joins(joins: Sequence[Join], system: System) -> tuple[Join, ...]:
    """Each join's pose made to fit the system's strategy, alone on the floor (a join waits
    until the others are clear of it: `RecordedJoins`)."""
    out = []
    for j in joins:
        fitter = PoseFitter(system.site, obstacles_of(system.config, system.site),
                            system.strategy.stepped)  # fmt: skip
        fitted = fitter.fit(j.carrier, j.pose, context=f"the join of {j.recorded}: ")
        if fitted.moved:
            j = dataclasses.replace(j, pose=(fitted.x, fitted.y, fitted.theta), moved=fitted.moved)
        out.append(j)
    return tuple(out)


def _derive(
    path: str | os.PathLike[str],
    events: Sequence[Event],
    scenario: Scenario,
    swap: dict[str, str],
    seed: int | None = None,
) -> tuple[tuple[Join, ...], RunConfig, int]:
    """The joins, the simulator config and the end of an imported run's counterfactual."""
    if not events:
        raise LogError(f"{path}: the log has no events to take a run from")
    period_ns = RunConfig().period_ms * 1_000_000
    joins, space = derive_joins(events, scenario, period_ns)
    if not joins:
        raise LogError(f"{path}: no carrier reports a state or a pose; nothing to re-run")
    ended = next((e for e in events if isinstance(e, RunEnded)), None)
    end_ns = (ended or events[-1]).t_ns
    last_join = max(j.t_ns for j in joins)
    if end_ns <= last_join:
        raise LogError(f"{path}: the recording ends at the last carrier's join; nothing to re-run")
    fields: dict[str, Any] = {**swap, "scenario": FLOOR, "carriers": space}
    if seed is not None:
        fields["seed"] = seed
    config = RunConfig(**fields, duration_s=(end_ns - last_join) / 1e9)
    config.check()
    return joins, config, end_ns


def _carrier_ids(carriers: list[str], scenario: Scenario) -> tuple[dict[str, str], int]:
    """Recorded id -> simulated id, and how many ids the scenario must have (see derive_joins)."""
    prefix = scenario.carriers.prefix
    numbers = {c: int(c[len(prefix) :]) for c in carriers if re.fullmatch(rf"{prefix}\d+", c)}
    space = max(numbers.values(), default=0)
    fleet = set(Carriers(space, prefix).ids) if space else set()
    if len(numbers) == len(carriers) and set(carriers) <= fleet:
        return {c: c for c in carriers}, space
    renamed = Carriers(len(carriers), prefix).ids
    return dict(zip(carriers, renamed, strict=True)), len(carriers)


def _pose_at(events: Sequence[Event], carrier: str, t_ns: int) -> tuple[float, float, float] | None:
    """The carrier's latest pose at or before `t_ns`, else its first after; None if none."""
    found = None
    for e in events:
        if isinstance(e, Pose) and e.carrier == carrier:
            if e.t_ns > t_ns and found is not None:
                break
            found = (e.x, e.y, e.theta)
            if e.t_ns > t_ns:
                break
    return found


def _config_of(header: Event) -> str:
    return header.config if isinstance(header, RunStarted) else "{}"
