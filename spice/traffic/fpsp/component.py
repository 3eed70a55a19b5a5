"""FPSP in the live system: prioritised spatial plans, the wait condition, straight lines.

Report 3.4 and 4.4.4. A goal request is planned at once on the costmap with
the remaining paths of the higher-priority carriers lethal around them and
every other carrier a lethal disk. Into a workstation the plan is the FPSP
path to its entry, then the straight line to the processing pose; out of it,
the straight line to the exit. When no prioritised path exists but one
ignoring the other carriers does, the carrier waits in place (the report's
wait condition) and the request is tried again; so are plans whose path a
carrier or a higher-priority plan has come to block.

Replanning is on events, checked once a second (Nav2's planner ran at 1 Hz):
waiting and failed requests are tried again, and a moving carrier whose
remaining path now passes within the lethal radii of another carrier or a
higher plan is planned again. A carrier has reached its goal within
`GOAL_TOLERANCE` of it. Priority: carrier ids ascending (`fixed`, the report's
choice), or one of the dynamic schemes of `spice.traffic.fpsp.planner`.
"""

from __future__ import annotations

import itertools
import math
from bisect import bisect_left, bisect_right
from collections.abc import Mapping
from typing import Any

from spice.events import (
    Event,
    FaultInjected,
    GoalReached,
    GoalSet,
    PlanEmitted,
    PlanFailed,
    Waypoint,
)
from spice.floor import CARRIER_RADIUS, WorkstationGeometry
from spice.kernel.component import Emitted, applies, reacts
from spice.kernel.roles import Traffic
from spice.sim.localisation import Localiser
from spice.sim.noise import NoiseSource, stream_id
from spice.traffic.fpsp.mask import Path, straight_line
from spice.traffic.fpsp.planner import FpspPlanner, Scheme, priority_order, promote

__all__ = ["GOAL_TOLERANCE", "REPLAN_PERIOD_NS", "FpspTraffic"]

GOAL_TOLERANCE = 0.15
#: How far past its exit pose a carrier leaving a workstation drives: so far that having
#: reached it (within GOAL_TOLERANCE) its disc is clear of the gantry, 5 cm to spare. With
#: 0.3 m a carrier the follower stopped short could count as out while 2 cm inside, and the
#: next workstation's call made that gantry solid around it.
EXIT_CLEARANCE = CARRIER_RADIUS + GOAL_TOLERANCE + 0.05
REPLAN_PERIOD_NS = 1_000_000_000


class FpspTraffic(Traffic):
    """The fixed-priority spatial planner; source id `fpsp`."""

    name = "fpsp"
    memos = ("_ahead",)

    def __init__(
        self,
        planner: FpspPlanner,
        stations: Mapping[str, WorkstationGeometry],
        parking: tuple[tuple[float, float], ...],
        scheme: Scheme = "fixed",
        seen: Localiser | None = None,
        *,
        skip_entry: float = 0.0,
        seed: int = 0,
    ) -> None:
        """`skip_entry`: the chance that a carrier called in omits the entry point and drives
        the straight line from where it is (the lab's 'straight-line planner' error, report
        5.2.2 item 1), drawn per call from the seed, the carrier and the call's time."""
        super().__init__(seen)
        self.skip_entry = skip_entry
        self._skips = NoiseSource(seed, stream_id("fpsp.skip_entry"), (1.0,))
        self.planner = planner
        self.stations = dict(sorted(stations.items()))
        self.parking = parking
        self.scheme = scheme
        self.goals: dict[str, GoalSet] = {}
        self.paths: dict[str, Path] = {}
        self.waiting: dict[str, str] = {}  # carrier -> why its request waits
        self.reached: set[str] = set()
        self.promoted: tuple[str, ...] = ()
        self._ahead: dict[str, tuple[Path, tuple[float, float], Path]] = {}
        """carrier -> (path, position, remaining path): `_remaining` of that path from there."""

    def forget(self) -> None:
        """Drop the remaining paths worked out so far, and the planner's goal fields."""
        self._ahead = {}
        self.planner.forget()

    # -- folding -------------------------------------------------------------

    @applies
    def _goal(self, event: GoalSet) -> None:
        self.goals[event.carrier] = event
        self.paths.pop(event.carrier, None)
        self.waiting[event.carrier] = "new goal"
        self.reached.discard(event.carrier)

    @applies
    def _plan(self, event: PlanEmitted) -> None:
        self.paths[event.carrier] = tuple((w.x, w.y) for w in event.waypoints)
        self.waiting.pop(event.carrier, None)

    @applies
    def _failed(self, event: PlanFailed) -> None:
        self.waiting[event.carrier] = event.reason
        self.paths.pop(event.carrier, None)
        if self.scheme == "promote-on-fail":
            self.promoted = promote(self.promoted, event.carrier)

    @applies
    def _lifted(self, event: FaultInjected) -> None:
        if event.kind == "moved_clear" and event.target in self.goals:
            self.paths.pop(event.target, None)
            self.waiting[event.target] = "moved clear"

    @applies
    def _reached(self, event: GoalReached) -> None:
        self.reached.add(event.carrier)
        self.paths.pop(event.carrier, None)

    # -- reacting ------------------------------------------------------------

    @reacts
    def _plan_now(self, event: GoalSet) -> Emitted:
        return self._try(event.carrier, event.t_ns)

    def tick(self, t_ns: int) -> Emitted:
        """Arrivals every period; once a second, retries and replans of blocked paths."""
        out: list[Event] = []
        for carrier in sorted(self.paths):
            goal = self.paths[carrier][-1]
            x, y = self.xy[carrier]
            if (
                carrier not in self.reached
                and math.hypot(x - goal[0], y - goal[1]) <= GOAL_TOLERANCE
            ):
                purpose = self.goals[carrier].purpose
                out.append(
                    GoalReached(t_ns=t_ns, source=self.name, carrier=carrier, purpose=purpose)
                )
        if t_ns % REPLAN_PERIOD_NS:
            return out
        for carrier in self._order():
            if carrier in self.waiting or (carrier in self.paths and self._blocked(carrier)):
                tried = self._try(carrier, t_ns)
                out.extend(tried)
                if tried and isinstance(tried[0], PlanEmitted):
                    break  # one new plan per period: the next is made seeing this one
        return out

    # -- views ---------------------------------------------------------------

    def plan_of(self, carrier: str) -> dict[str, Any] | None:
        """The rest of the carrier's path, from the waypoint it is heading for."""
        if carrier not in self.paths:
            return None
        return {"planner": "fpsp", "waypoints": [list(p) for p in self.remaining(carrier)]}

    # -- helpers -------------------------------------------------------------

    def _order(self) -> tuple[str, ...]:
        # The path lengths only order `shortest-remaining`; the other schemes
        # would measure every path on each call (once per plan tried) for nothing.
        left = None
        if self.scheme == "shortest-remaining":
            left = {c: _length(p) for c, p in self.paths.items()}
        return priority_order(self.scheme, sorted(self.goals), left, self.promoted)

    def _higher(self, carrier: str) -> dict[str, Path]:
        order = self._order()
        rank = order.index(carrier) if carrier in order else len(order)
        return {c: self._remaining(c) for c in order[:rank] if c in self.paths}

    def remaining(self, carrier: str) -> Path:
        """The carrier's path from the point nearest to where it is."""
        return self._remaining(carrier)

    def _remaining(self, carrier: str) -> Path:
        path, here = self.paths[carrier], self.xy[carrier]
        # Asked again for every lower carrier planned in the same period (as a
        # higher plan): kept until the path or the position (a new tuple with
        # every Pose) changes. The cache holds both, so `is` cannot meet a new
        # object at a recycled address.
        cached = self._ahead.get(carrier)
        if cached is not None and cached[0] is path and cached[1] is here:
            return cached[2]
        x, y = here
        # The first point of least squared distance, as min() with a key would pick it.
        nearest, best = 0, math.inf
        for i, (px, py) in enumerate(path):
            d = (px - x) ** 2 + (py - y) ** 2
            if d < best:
                nearest, best = i, d
        rest = path[nearest:]
        self._ahead[carrier] = (path, here, rest)
        return rest

    def _blocked(self, carrier: str) -> bool:
        """Whether another carrier now stands on this carrier's remaining path."""
        ahead = self._remaining(carrier)[1:]
        if not ahead:
            return False
        limit = self.planner.robot_keep_out
        # Only a carrier inside the path's bounding box grown by the limit can
        # be that near a point of it; the 1 um margin keeps rounding from ever
        # skipping one the exact test below would count. Which carrier blocks
        # does not matter, only whether one does, so no order is needed.
        reach = limit + 1e-6
        xs, ys = [px for px, _ in ahead], [py for _, py in ahead]
        x_lo, x_hi, y_lo, y_hi = min(xs) - reach, max(xs) + reach, min(ys) - reach, max(ys) + reach
        near = limit * limit
        for other, (ox, oy) in self.xy.items():
            if other == carrier or not (x_lo <= ox <= x_hi and y_lo <= oy <= y_hi):
                continue
            for px, py in ahead:
                if (px - ox) ** 2 + (py - oy) ** 2 < near:
                    return True
        return False

    def _try(self, carrier: str, t_ns: int) -> list[Event]:
        goal = self.goals.get(carrier)
        if goal is None or carrier not in self.xy:
            return []
        path, reason = self._path_for(carrier, goal)
        if path is None:
            if self.waiting.get(carrier) == reason:
                return []  # still waiting for the same reason: nothing new to say
            return [
                PlanFailed(
                    t_ns=t_ns, source=self.name, carrier=carrier, planner="fpsp", reason=reason
                )
            ]
        straight = goal.purpose == "exit" or (
            goal.purpose == "processing" and self._skips_entry(carrier, goal)
        )
        planner = "straight" if straight else "fpsp"
        waypoints = tuple(Waypoint(x=x, y=y) for x, y in path)
        return [
            PlanEmitted(
                t_ns=t_ns,
                source=self.name,
                carrier=carrier,
                planner=planner,
                start_step=0,
                waypoints=waypoints,
            )
        ]

    def _path_for(self, carrier: str, goal: GoalSet) -> tuple[Path | None, str]:
        here = self.xy[carrier]
        if goal.purpose == "exit" and self.waiting.get(carrier) == "moved clear":
            # Lifted clear of the gantry by the operator: the exit is done where it landed.
            # Driving back to the exit from the spot it was lifted to put it where it had
            # been stuck, to be lifted again every 20 s (5 times in one 5-carrier run).
            return (here,), ""
        if goal.purpose == "exit":
            # On through the exit until clear of the gantry: a carrier stopping
            # on the exit pose stands on the lethal footprint's edge, where no
            # plan can start (the report's "stuck in workstation").
            station = self._station(goal)
            ex, ey, h = station.exit.x, station.exit.y, station.exit.theta
            out = (ex + EXIT_CLEARANCE * math.cos(h), ey + EXIT_CLEARANCE * math.sin(h))
            return straight_line(here, out), ""
        target = (goal.x, goal.y)
        tail: Path = ()
        if goal.purpose == "processing" and self._skips_entry(carrier, goal):
            station = self._station(goal)
            return straight_line(here, (station.processing.x, station.processing.y)), ""
        if goal.purpose == "processing":
            station = self._station(goal)
            target = (station.entry.x, station.entry.y)
            tail = straight_line(target, (station.processing.x, station.processing.y))[1:]
        elif goal.purpose == "park":
            target = self._parking_spot(carrier)
        robots = {c: xy for c, xy in self.xy.items() if c != carrier}
        result = self.planner.plan(
            carrier, here, target, plans_of_higher=self._higher(carrier), robots=robots
        )
        if result.outcome == "path":
            return result.path + tail, ""
        return None, "wait" if result.outcome == "wait" else "no path"

    def _skips_entry(self, carrier: str, goal: GoalSet) -> bool:
        """Whether this call's plan omits the entry point (the same answer on every retry)."""
        if not self.skip_entry:
            return False
        # Keyed by the call (its goal's time, in ms) and the carrier's name, not by any
        # count: a fold of the log from anywhere asks the same question the run asked.
        key = goal.t_ns // 1_000_000 * 1000 + stream_id(carrier) % 1000
        (u,) = self._skips.uniform(key)
        return u < self.skip_entry

    def _station(self, goal: GoalSet) -> WorkstationGeometry:
        best = min(
            self.stations.items(),
            key=lambda kv: (
                math.hypot(kv[1].processing.x - goal.x, kv[1].processing.y - goal.y),
                kv[0],
            ),
        )
        return best[1]

    def _parking_spot(self, carrier: str) -> tuple[float, float]:
        """The nearest parking spot no other carrier stands on or is headed to."""
        x, y = self.xy[carrier]
        taken = [xy for c, xy in self.xy.items() if c != carrier]
        taken += [p[-1] for c, p in self.paths.items() if c != carrier and p]
        # Sorted by x, so each spot is tested only against the points within
        # reach of it in x (with 50 carriers, every spot against a hundred
        # points was most of planning a park); the 1 um margin keeps rounding
        # from ever leaving out a point the exact test would count.
        taken.sort()
        xs = [tx for tx, _ in taken]
        reach = 0.5 + 1e-6
        free = []
        for spot in self.parking:
            near = taken[bisect_left(xs, spot[0] - reach) : bisect_right(xs, spot[0] + reach)]
            if all((spot[0] - tx) ** 2 + (spot[1] - ty) ** 2 >= 0.5**2 for tx, ty in near):
                free.append(spot)
        if not free:
            return (x, y)
        return min(free, key=lambda s: ((s[0] - x) ** 2 + (s[1] - y) ** 2, s))


def _length(path: Path) -> float:
    return sum(math.hypot(b[0] - a[0], b[1] - a[1]) for a, b in itertools.pairwise(path))
