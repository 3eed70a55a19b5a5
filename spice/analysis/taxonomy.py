"""The error taxonomy of report 5.2.2, detected from a run's log by written rules.

The testers noted collisions, deadlocks and bugs by hand. Here each category
is a rule over the events of the metrics window (see `spice.analysis.metrics`):

- **Collisions** are counted once per *encounter* of two carriers, as a
  tester watching them would: from the pair's first `Contact` until they
  have been apart (centres more than 2 radii + 5 cm, the simulator's own
  separation distance plus a cell) for `MERGE_S`. A pair that parts by a
  millimetre through localisation noise and touches again, or scrapes
  twice while passing, is one collision, not several. An encounter counts
  when its first contact is in the window.
- **fatal collision**: an encounter the carriers could not end themselves
  (report: "unable to move further ... one robot would manually be moved
  away"): one of them was lifted clear by the operator while the two still
  touched, or they stayed together for `HELD_S` (the operator's 20 s of
  patience, `spice.fleets.operator.STUCK_NS`; STAP runs have no operator).
  One still open at the window's end, shorter than that, is judged by its
  first contact's flags: fatal when neither could move away
  (`a_can_escape` and `b_can_escape` both false).
- **small collision**: an encounter the carriers ended themselves ("would
  scrape each other but would be able to continue moving").

  Why by outcome and not by the first contact's flags alone: a carrier that
  stands (v = 0) cannot "escape", so the flags called a carrier brushing
  past a waiting one fatal although the two parted by themselves seconds
  later (6 of 13 carrier contacts of six 5-carrier FPSP runs). The flags
  stay in the log, and in the `contacts` SQL view, for who wants them.
- **system error**: a carrier entering ERROR (a goal not reached in time,
  dropped by its workstation), or lost to the swarm manager (`AgentLost`:
  no heartbeat for 10 s; its task is written off). A link that drops and
  comes back within the timeouts is no error.
- The operator's rescues (`FaultInjected` kind `moved_clear`, what the
  testers did by hand) are classified by where the carrier was when it was
  lifted, its last pose before the lift:
  - while in an encounter with another carrier: part of that (fatal)
    collision, not counted again;
  - **stuck in workstation**: its disc was within 5 cm of a workstation
    gantry other than the one that called it in;
  - **deadlock (no collision)**: its last answer from the planner was to
    wait (`PlanFailed` reason `wait`), or another carrier stood within
    0.6 m of it;
  - **unable to move**: anything else (it had a path and room, and did not
    move).
- **straight-line planner**: a carrier arriving at a processing pose whose
  way in omitted the entry point (report 5.2.2 item 1: the straight-line
  planner applied from where the carrier stood); only for spatial planners,
  where the entry is a pose (STAP's lanes are cells). In a simulated run the
  plans are SPICE's own, so the rule reads them: the carrier's last plan since
  it was called in was the straight-line planner's. A path rule ("it passed
  within 0.15 m of the entry") called a follower that rounds the corner at
  the entry, as DWB does (5.3), a skip: 19 "skips" per 600 s run of the lab
  profile, where the report saw 0 for FPSP-SQ. An imported run's plans come
  from its own markers, which do not say which planner drew them: there the
  path rule judges, as a tester watching would.

Every category is counted for every strategy, but not every one applies to
every strategy, as the report's tables 5.1-5.3 mark with '-' (`applies`): the
rescue categories (stuck in workstation, deadlock, unable to move) and the
straight-line planner belong to path planners (FPSP), whose carriers the
testers freed by hand; a small collision, one the carriers end themselves,
was noted for the stepped planner (STAP) only. A count in a category that
does not apply is still a count: a report shows it, it never drops it.
"""

from __future__ import annotations

import dataclasses
import json
import math
from collections import Counter
from collections.abc import Iterable, Mapping
from dataclasses import dataclass

import numpy as np

from spice.errors import SpiceError
from spice.events import (
    AgentLost,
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
from spice.floor.discs import disc_hits_polygon
from spice.kernel.config import RunConfig
from spice.kernel.strategies import strategy, strategy_names
from spice.log import LogReader
from spice.runtime.assemble import layout_turned
from spice.scenario import Scenario, load_scenario
from spice.scenario.embedded import scenario_path

__all__ = [
    "CATEGORIES",
    "HELD_S",
    "MERGE_S",
    "TOPICS",
    "Gantries",
    "NoFloor",
    "applies",
    "classify_errors",
    "errors_of",
    "gantries_of",
    "stepped",
]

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
        AgentLost,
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
#: The categories of report 5.2.2 that describe a path planner's (FPSP's) failures only:
#: its table 5.1-5.3 columns for STAP have '-' there.
_PATH_ONLY = frozenset(
    {"straight-line planner", "stuck in workstation", "deadlock (no collision)", "unable to move"}
)
#: ... and those noted for a stepped planner (STAP) only ('-' for FPSP).
_STEPPED_ONLY = frozenset({"small collision"})
#: Apart this long, a pair's next contact is a new collision (module docstring).
MERGE_S = 2.0
#: Together this long without parting, a collision is fatal (the operator's 20 s).
HELD_S = 20.0
_RADIUS = 0.22
_PARTED = 2 * _RADIUS + 0.05
_GANTRY_MARGIN = 0.05
_NEAR = 0.6
_ENTRY = 0.15
_NS = 1_000_000_000


@dataclass(slots=True)
class _Encounter:
    """Two carriers from their first contact until they have been apart for MERGE_S."""

    first_ns: int
    counted: bool
    """Its first contact was in the window."""
    flags_fatal: bool
    parted_ns: int | None = None


class _Encounters:
    """The open encounters of carrier pairs, closed into fatal or small collisions."""

    def __init__(self, counts: Counter[str]) -> None:
        self.counts = counts
        self.open: dict[frozenset[str], _Encounter] = {}

    def contact(self, e: Contact, inside: bool) -> None:
        pair = frozenset((e.a, e.b))
        known = self.open.get(pair)
        if known is not None and (
            known.parted_ns is None or e.t_ns - known.parted_ns <= MERGE_S * _NS
        ):
            known.parted_ns = None  # the same encounter goes on
            return
        if known is not None:
            self._close(pair, fatal=False)
        fatal = not e.a_can_escape and not e.b_can_escape
        self.open[pair] = _Encounter(e.t_ns, inside, fatal)

    def pose(self, t_ns: int, carrier: str, xy: Mapping[str, tuple[float, float]]) -> None:
        for pair in sorted(p for p in self.open if carrier in p):
            enc = self.open[pair]
            a, b = sorted(pair)
            apart = math.dist(xy[a], xy[b]) > _PARTED
            if not apart:
                enc.parted_ns = None
            elif enc.parted_ns is None:
                enc.parted_ns = t_ns
                if t_ns - enc.first_ns >= HELD_S * _NS:
                    self._close(pair, fatal=True)  # stuck together until something freed them
            elif t_ns - enc.parted_ns > MERGE_S * _NS:
                self._close(pair, fatal=False)

    def rescue(self, carrier: str) -> bool:
        """Close the carrier's encounters; whether it was lifted out of one (a fatal collision)."""
        lifted_out = False
        for pair in sorted(p for p in self.open if carrier in p):
            together = self.open[pair].parted_ns is None
            self._close(pair, fatal=together)
            lifted_out = lifted_out or together
        return lifted_out

    def finish(self, end_ns: int) -> None:
        for pair in sorted(self.open):
            enc = self.open[pair]
            if enc.parted_ns is not None:
                self._close(pair, fatal=False)
            else:
                self._close(pair, fatal=enc.flags_fatal or end_ns - enc.first_ns >= HELD_S * _NS)

    def _close(self, pair: frozenset[str], fatal: bool) -> None:
        if self.open.pop(pair).counted:
            self.counts["fatal collision" if fatal else "small collision"] += 1


#: Each workstation's entry pose and gantry footprint (4 x 2 corners), by workstation id.
Gantries = dict[str, tuple[Pose2D, np.ndarray]]


def gantries_of(scenario: Scenario) -> Gantries:
    """The gantries the rules judge by, from a scenario's workstations."""
    out: Gantries = {}
    for ws in scenario.workstations:
        g = ws.geometry()
        out[ws.id] = (g.entry, np.asarray(g.footprint))
    return out


class NoFloor(SpiceError):
    """A run's errors cannot be put in categories: there is no floor to judge them by."""


def errors_of(
    log: LogReader,
    window: tuple[int, int],
    floors: dict[tuple[str, bool], Gantries | NoFloor] | None = None,
) -> dict[str, int]:
    """Counts per category of a log's events in `window`: the one way to classify a run.

    The rules judge by the gantries the run stood among: its scenario's, in
    the layout its profile and strategy put them (`scenario_of`), read from
    the log's `RunStarted`. `floors` keeps the floors loaded across calls.
    NoFloor says why there is none.
    """
    header = next(iter(log.events([RunStarted.topic])), None)
    if not isinstance(header, RunStarted):
        raise NoFloor("the log has no RunStarted to name its scenario")
    try:
        named = json.loads(header.config)
    except ValueError:
        named = None
    if not isinstance(named, dict) or "scenario" not in named:
        raise NoFloor("its RunStarted.config names no scenario")
    try:
        meta = log.metadata()
        config = RunConfig.from_json(header.config).pinned(log.run_metadata().profile_params)
        # The copy of its scenario a scenario file's log carries.
        config = dataclasses.replace(config, scenario=scenario_path(config.scenario, meta))
    except SpiceError:
        raise NoFloor("its RunStarted.config is not a run configuration") from None
    floors = {} if floors is None else floors
    try:
        turned = layout_turned(config)
    except SpiceError:  # an imported run's unknown strategy: the scenario's own layout
        turned = False
    key = (config.scenario, turned)
    if key not in floors:
        try:
            scenario = load_scenario(config.scenario)
            floors[key] = gantries_of(scenario.with_original_layout() if turned else scenario)
        except SpiceError as err:
            floors[key] = NoFloor(f"its scenario cannot be loaded ({err})")
    floor = floors[key]
    if isinstance(floor, NoFloor):
        raise NoFloor(str(floor))
    # A simulated run's plans are SPICE's planners' own, and say which planner drew them.
    planned = log.run_metadata().imported_from is None
    return classify_errors(log.events(list(TOPICS)), window, floor, planned=planned)


def applies(category: str, stepped: bool) -> bool:
    """Whether `category` applies to a strategy whose plans are stepped (True) or paths.

    The rule of the report's tables 5.1-5.3 ('-' where it does not); ValueError
    for a name that is not one of `CATEGORIES`.
    """
    if category not in CATEGORIES:
        raise ValueError(f"{category!r} is not an error category; expected one of {CATEGORIES}")
    return category not in (_PATH_ONLY if stepped else _STEPPED_ONLY)


def stepped(name: str) -> bool | None:
    """Whether the strategy called `name` executes its plans in synchronised steps, from the
    registry; None for a strategy SPICE does not know (an imported run's `unknown`)."""
    return strategy(name).stepped if name in strategy_names() else None


def _spatial(name: str) -> bool:
    """Whether a strategy's plans are paths (its entries are poses), not stepped cells; a
    strategy SPICE does not know counts as spatial."""
    return stepped(name) is not True


def classify_errors(
    events: Iterable[Event],
    window: tuple[int, int],
    gantries: Mapping[str, tuple[Pose2D, np.ndarray]],
    *,
    planned: bool = False,
) -> dict[str, int]:
    """Counts per category (`CATEGORIES`) of the events in `window` = (start_ns, end_ns).

    `gantries` maps workstation ids to (entry pose, 4 x 2 footprint corners).
    `planned`: the plans are SPICE's planners' own (a simulated run), so a
    straight-line error is a straight-line plan into the workstation, not a
    path that missed the entry.
    """
    start, end = window
    counts: Counter[str] = Counter({c: 0 for c in CATEGORIES})
    encounters = _Encounters(counts)
    xy: dict[str, tuple[float, float]] = {}
    called: dict[str, str] = {}
    passed_entry: dict[str, bool] = {}
    straight: dict[str, bool] = {}  # the last plan since the call was a straight line
    waiting: set[str] = set()
    spatial = False
    for e in events:
        if e.t_ns > end:
            break
        inside = e.t_ns >= start
        if isinstance(e, RunStarted):
            spatial = _spatial(e.strategy)
        elif isinstance(e, Pose) and e.source != "operator":
            xy[e.carrier] = (e.x, e.y)
            encounters.pose(e.t_ns, e.carrier, xy)
            ws = called.get(e.carrier)
            if ws is not None and not passed_entry[e.carrier]:
                entry = gantries[ws][0]
                passed_entry[e.carrier] = math.hypot(e.x - entry.x, e.y - entry.y) <= _ENTRY
        elif isinstance(e, Contact) and e.b in xy and e.a in xy:
            encounters.contact(e, inside)
        elif isinstance(e, CarrierCalled):
            # A workstation the scenario does not know (an imported run's) has no entry to judge.
            called[e.carrier] = e.workstation
            passed_entry[e.carrier] = e.workstation not in gantries
            straight[e.carrier] = False
        elif isinstance(e, CarrierArrived) and e.at == "processing":
            if planned:
                skipped = straight.get(e.carrier, False) and e.workstation in gantries
            else:
                skipped = not passed_entry.get(e.carrier, True)
            if inside and spatial and skipped:
                counts["straight-line planner"] += 1
        elif isinstance(e, CarrierArrived) and e.at == "exit":
            called.pop(e.carrier, None)
        elif isinstance(e, PlanFailed):
            if e.reason == "wait":
                waiting.add(e.carrier)
        elif isinstance(e, PlanEmitted):
            waiting.discard(e.carrier)
            if e.carrier in called:
                straight[e.carrier] = e.planner == "straight"
        elif isinstance(e, StateChanged) and e.new == "ERROR" and e.old != "ERROR" and inside:
            counts["system error"] += 1
        elif isinstance(e, AgentLost) and inside and e.agent in xy:
            counts["system error"] += 1  # a carrier lost to the swarm (and its task with it)
        elif isinstance(e, FaultInjected) and inside and e.kind == "moved_clear":  # noqa: SIM102
            # A lift during an encounter is part of that collision (`rescue` records it).
            if e.target in xy and not encounters.rescue(e.target):
                counts[_rescue(e.target, xy, called, waiting, gantries)] += 1
    encounters.finish(end)
    return dict(counts)


def _rescue(
    carrier: str,
    xy: Mapping[str, tuple[float, float]],
    called: Mapping[str, str],
    waiting: set[str],
    gantries: Mapping[str, tuple[Pose2D, np.ndarray]],
) -> str:
    x, y = xy[carrier]
    for ws, (_, corners) in sorted(gantries.items()):
        if ws != called.get(carrier) and disc_hits_polygon(x, y, _RADIUS + _GANTRY_MARGIN, corners):
            return "stuck in workstation"
    others = [p for c, p in xy.items() if c != carrier]
    near = any(math.hypot(x - ox, y - oy) < _NEAR for ox, oy in others)
    if carrier in waiting or near:
        return "deadlock (no collision)"
    return "unable to move"
