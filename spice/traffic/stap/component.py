"""STAP in the live system: token passing, planning on request, synchronised steps.

Report 4.4.5. Carriers join the token where they are switched on; a carrier
without a plan is a static obstacle. A goal request (`GoalSet`) is planned at
once from the carrier's cell at the current step; when no plan exists yet
the request waits and is tried again whenever the token changed (a step was
taken, a plan committed, a carrier joined). Execution is tick-synchronised:
the step advances when every carrier still on its plan is within
`STEP_TOLERANCE` of its cell, and a carrier whose plan is done and that
stands within `GOAL_TOLERANCE` of its goal has reached it.

State changes only in `apply` handlers (the token is committed from the
`PlanEmitted` event, not when the plan is made), so folding a recorded log
rebuilds exactly the planner the run had.
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

from spice.events import (
    AgentLost,
    CarrierJoined,
    Event,
    GoalReached,
    GoalSet,
    PlanEmitted,
    PlanFailed,
    StepAdvanced,
    Waypoint,
)
from spice.kernel.component import Emitted, applies, reacts
from spice.kernel.roles import Traffic
from spice.sim.localisation import Localiser
from spice.traffic.errors import GoalTakenError, TrafficError
from spice.traffic.model import Cell, Plan
from spice.traffic.stap.grid import UNREACHABLE, Grid
from spice.traffic.stap.layout import StapLayout
from spice.traffic.stap.planner import plan
from spice.traffic.stap.reservations import Token

__all__ = ["GOAL_TOLERANCE", "STEP_TOLERANCE", "StapTraffic", "plans_of"]

#: Report 4.4.5: carriers count as at their point within 0.25 m.
STEP_TOLERANCE = 0.25
#: The tracking controller stops within d_max = 0.1 m of its goal as it sees it;
#: the true pose may differ by the localisation noise, hence the margin.
GOAL_TOLERANCE = 0.15


_Watch = tuple[tuple[tuple[str, float, float], ...], tuple[tuple[str, float, float], ...]]
"""What `StapTraffic.tick` checks: (arriving, moving) carriers with the centre each must be near."""


@dataclass(slots=True)
class _Request:
    goal: GoalSet
    failed: bool = False


class StapTraffic(Traffic):
    """The space-time planner with token passing; source id `stap`."""

    name = "stap"
    memos = ("_watch",)

    def __init__(
        self, layout: StapLayout, spacing: bool = True, seen: Localiser | None = None
    ) -> None:
        super().__init__(seen)
        self.layout = layout
        self.spacing = spacing
        self.token = Token(layout.token_grid)
        self.step = 0
        self.plans: dict[str, Plan] = {}
        self.purpose: dict[str, str] = {}
        self.pending: dict[str, _Request] = {}
        self.reached: set[str] = set()
        self._watch: _Watch | None = None
        """What `tick` checks, from plans, step and arrivals; None when one of them changed."""

    def forget(self) -> None:
        """Drop the watch list (and the layout's distance tables)."""
        self._watch = None
        self.layout.forget()

    # -- folding -------------------------------------------------------------

    @applies
    def _joined(self, event: CarrierJoined) -> None:
        self.token.join(event.carrier, self.layout.cell_of(event.x, event.y))
        self.reached.add(event.carrier)
        self._watch = None

    @applies
    def _goal(self, event: GoalSet) -> None:
        self.pending[event.carrier] = _Request(event)
        self.purpose[event.carrier] = event.purpose
        self.reached.discard(event.carrier)
        self._watch = None

    @applies
    def _plan(self, event: PlanEmitted) -> None:
        cells = tuple(self.layout.cell_of(w.x, w.y) for w in event.waypoints)
        committed = Plan(agent=event.carrier, t0=event.start_step, cells=cells)
        self.token.commit(committed)
        self.plans[event.carrier] = committed
        self.pending.pop(event.carrier, None)
        self._watch = None

    @applies
    def _failed(self, event: PlanFailed) -> None:
        self.pending[event.carrier].failed = True

    @applies
    def _advanced(self, event: StepAdvanced) -> None:
        self.step = event.step
        self.token.advance(event.step)
        self._watch = None

    @applies
    def _reached(self, event: GoalReached) -> None:
        self.reached.add(event.carrier)
        self.plans.pop(event.carrier, None)
        self._watch = None

    @applies
    def _lost(self, event: AgentLost) -> None:
        # A lost carrier no longer moves: the others' steps must not wait for it (they
        # would wait for ever). It stays in the token where its plan had it now.
        carrier = event.agent
        held = self.plans.pop(carrier, None)
        self.pending.pop(carrier, None)
        if held is None:
            return
        self.reached.add(carrier)
        self._watch = None
        here = self.token.position(carrier, self.step)
        # Refused when its cell is another's goal: its old reservations stand, still safe.
        with contextlib.suppress(TrafficError):
            self.token.commit(Plan(agent=carrier, t0=self.step, cells=(here,)))

    # -- reacting ------------------------------------------------------------

    @reacts
    def _plan_now(self, event: GoalSet) -> Emitted:
        return self._try(event.carrier, event.t_ns)

    @reacts
    def _retry(self, event: StepAdvanced | PlanEmitted | CarrierJoined) -> Emitted:
        """The token changed: try the waiting requests again, one plan at a time.

        Each plan must see the ones before it committed, so a success ends
        the round; the `PlanEmitted` it causes starts the next one.
        """
        out: list[Event] = []
        for carrier in sorted(self.pending):
            tried = self._try(carrier, event.t_ns)
            out.extend(tried)
            if tried and isinstance(tried[0], PlanEmitted):
                break
        return out

    def tick(self, t_ns: int) -> Emitted:
        """Advance the step when every moving carrier is on its cell; report arrivals."""
        # Which carriers to watch and the cell centres they are held to change
        # only with a plan, a step or an arrival, not with the poses checked
        # every period: they are worked out once per change.
        watch = self._watch
        if watch is None:
            watch = self._watch = self._watchlist()
        arriving, moving = watch
        xy, hypot = self.xy, math.hypot
        out: list[Event] = []
        for carrier, gx, gy in arriving:
            x, y = xy[carrier]
            if hypot(x - gx, y - gy) <= GOAL_TOLERANCE:
                purpose = self.purpose.get(carrier, "")
                out.append(
                    GoalReached(t_ns=t_ns, source=self.name, carrier=carrier, purpose=purpose)
                )
        if not moving:
            return out
        for carrier, cx, cy in moving:  # a loop, not all(): a generator costs more here
            x, y = xy[carrier]
            if hypot(x - cx, y - cy) <= STEP_TOLERANCE:
                continue
            return out  # (not `>`: a NaN position holds the step, as it always has)
        out.append(StepAdvanced(t_ns=t_ns, source=self.name, step=self.step + 1))
        return out

    # -- views ---------------------------------------------------------------

    def plan_of(self, carrier: str) -> dict[str, Any] | None:
        """The carrier's STAP cells from the current step to its plan's end."""
        plan = self.plans.get(carrier)
        if plan is None:
            return None
        first = min(max(self.step, plan.t0), plan.t_end)
        return {
            "planner": "stap",
            "from_step": self.step,
            "waypoints": [
                list(self.layout.centre(plan.cell_at(t))) for t in range(first, plan.t_end + 1)
            ],
        }

    def synchronised_step(self) -> int | None:
        """The step all carriers' plans are executed at."""
        return self.step

    # -- helpers -------------------------------------------------------------

    def _aim(self, goal: GoalSet, here: Cell) -> tuple[Cell, Grid]:
        """The goal cell and the grid to plan on, from where the carrier is now."""
        layout = self.layout
        if goal.purpose in ("processing", "exit"):
            ws = self._station_at(goal)
            station = layout.stations[ws]
            if goal.purpose == "processing":
                return station.processing, layout.enter[ws]
            return station.exit, layout.leave[ws]
        grid = self._grid_from(here)
        if goal.purpose == "park":
            return self._parking_cell(goal.carrier, here, grid), grid
        return layout.cell_of(goal.x, goal.y), grid

    def _grid_from(self, here: Cell) -> Grid:
        """The grid of an ordinary plan from `here`: out of a lane or the start if it is there."""
        layout = self.layout
        leaving = layout.leaving(here)
        if leaving is not None:
            return leaving
        for ws, station in sorted(layout.stations.items()):
            if here in station.lane:
                # Out through the exit once processed, back through the entry before.
                k = station.lane.index(station.processing)
                return layout.leave[ws] if station.lane.index(here) >= k else layout.enter[ws]
        return layout.base

    def _station_at(self, goal: GoalSet) -> str:
        cell = self.layout.cell_of(goal.x, goal.y)
        for ws, station in sorted(self.layout.stations.items()):
            if cell in station.lane or cell == station.exit:
                return ws
        raise AssertionError(f"goal {goal} is at no workstation")

    def _parking_cell(self, carrier: str, here: Cell, grid: Grid) -> Cell:
        """The nearest free parking cell: here if it is one, else by distance, then cell."""
        if here in self.layout.parking:
            return here
        distances = grid.distances(here)
        best: tuple[int, Cell] | None = None
        for cell in self.layout.parking:
            if self.token.occupant(cell, self.step) is not None or self._goal_taken(carrier, cell):
                continue
            d = distances[grid.index(cell)] if grid.is_free(cell) else UNREACHABLE
            if best is None or (d, cell) < best:
                best = (d, cell)
        return here if best is None else best[1]

    def _goal_taken(self, carrier: str, cell: Cell) -> bool:
        try:
            self.token.check_goal(carrier, cell)
        except GoalTakenError:
            return True
        return False

    def _try(self, carrier: str, t_ns: int) -> list[Event]:
        request = self.pending.get(carrier)
        if request is None:
            return []
        start = self.token.position(carrier, self.step)
        cell, grid = self._aim(request.goal, start)
        found: Plan | None = None
        if not grid.is_free(start):
            # Still on its way along the last plan, or on the start cell: the
            # next try comes when it has moved.
            reason = "the carrier is where this plan cannot start"
        else:
            try:
                found = plan(
                    self.token, carrier, start, cell, self.step, spacing=self.spacing, grid=grid
                )
                reason = "no conflict-free path within the horizon"
            except GoalTakenError:
                reason = "the goal cell is taken"
        if found is None:
            if request.failed:
                return []
            return [
                PlanFailed(
                    t_ns=t_ns, source=self.name, carrier=carrier, planner="stap", reason=reason
                )
            ]
        waypoints = tuple(Waypoint(x=x, y=y) for x, y in map(self.layout.centre, found.cells))
        return [
            PlanEmitted(
                t_ns=t_ns,
                source=self.name,
                carrier=carrier,
                planner="stap",
                start_step=found.t0,
                waypoints=waypoints,
            )
        ]

    def _watchlist(self) -> _Watch:
        """Carriers whose plan is done but not their goal, and carriers still on their plan.

        Each with the centre of the cell it must be near: its goal (within
        `GOAL_TOLERANCE`), or its cell at the current step (within
        `STEP_TOLERANCE`) for the step to advance.
        """
        centre, step = self.layout.centre, self.step
        arriving = tuple(
            (c, *centre(p.goal))
            for c, p in sorted(self.plans.items())
            if step >= p.t_end and c not in self.reached
        )
        moving = tuple(
            (c, *centre(p.cell_at(step))) for c, p in self.plans.items() if p.t_end > step
        )
        return arriving, moving


def plans_of(layout: StapLayout, events: Iterable[Event]) -> list[Plan]:
    """The STAP plans a log's `PlanEmitted` events gave, as grid plans for the validator."""
    return [
        Plan(
            agent=e.carrier,
            t0=e.start_step,
            cells=tuple(layout.cell_of(w.x, w.y) for w in e.waypoints),
        )
        for e in events
        if isinstance(e, PlanEmitted) and e.planner == "stap"
    ]
