"""The test operator of report 5.1.1: carriers are switched on one after another.

All carriers start from one shared pose. The report started the next robot
once the last one "has a plan to enter the first workstation"; here the next
carrier is switched on once the last one has registered (left STARTUP) and
every carrier is at least `CLEAR_DISTANCE` from the start pose, so two
carriers are never put on one spot. On a floor with a start pose per carrier
each is switched on at its own, once no carrier stands within `OWN_CLEARANCE`
of it: a body's width, not the room a shared pose needs for the next carrier
to be put down (1 m kept every next carrier waiting for the last to drive
off, two minutes to switch on 100). The ten minutes of the protocol are
timed from the moment the last carrier was switched on.

A floor too full to clear the start pose would never let every carrier
on; after `JOIN_LIMIT_NS` the protocol's clock starts with the carriers
that made it (the rest stay off, and the run's end says how many).

With `rescue` set (the FPSP strategies), the operator also does what the
testers did by hand (report 5.2.2): a carrier that has a goal but has not
moved 5 cm in `STUCK_NS` (a deadlock, a carrier pinned against a gantry) is
lifted to the nearest free spot of `rescue` at least `LIFT_MIN` away (the
testers moved it *clear*), and the lift is logged as an
intervention (`FaultInjected` kind `moved_clear`, then the new `Pose`).

It also injects the faults the scenario schedules (`[[faults]]`: a carrier's
link drops, or comes back), each at the first period at or after its time
after the protocol's start, with source `faults`.

The carriers it switches on, its interventions and the faults are the run's inputs: a
re-planned run keeps them as recorded instead of deciding them again.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from spice.events import (
    CarrierJoined,
    Event,
    FaultInjected,
    GoalReached,
    GoalSet,
    Pose,
    StateChanged,
)
from spice.events.kinds import CarrierStateName, carrier_state
from spice.floor import Pose2D
from spice.kernel.component import Component, Emitted, applies
from spice.scenario import Fault
from spice.sim.noise import NoiseSource, stream_id

__all__ = [
    "CLEAR_DISTANCE",
    "FAULTS",
    "JOIN_LIMIT_NS",
    "LIFT_MIN",
    "OWN_CLEARANCE",
    "STUCK_NS",
    "Operator",
]

CLEAR_DISTANCE = 1.0
#: How far every other carrier must be from a carrier's own start pose to switch it on
#: there: two PolyBot radii (0.44 m) and 6 cm of localisation and drift.
OWN_CLEARANCE = 0.5
JOIN_LIMIT_NS = 600_000_000_000
STUCK_NS = 20_000_000_000
#: A lift takes a carrier at least this far (m), off the spot it was stuck on.
LIFT_MIN = 0.5
_MOVED = 0.05
_S = 1_000_000_000
#: The source of the faults a scenario schedules (an input of the run).
FAULTS = "faults"


class Operator(Component):
    """Switch carriers on at the start pose, one after another; source id `operator`."""

    name = "operator"

    def __init__(
        self,
        carriers: tuple[str, ...],
        start: Pose2D | Sequence[Pose2D],
        duration_ns: int,
        rescue: tuple[tuple[float, float], ...] = (),
        recorded: Sequence[Event] | None = None,
        faults: Sequence[Fault] = (),
        *,
        stuck_ns: int = STUCK_NS,
        rescue_delay_ns: int = 0,
        join_delay_ns: int = 0,
        seed: int = 0,
    ) -> None:
        """`stuck_ns`: how long a carrier with a goal stays within 5 cm before it counts as
        stuck; `rescue_delay_ns`: how much later the tester has noticed, walked over and
        lifted it (the lab profile's operator); `join_delay_ns`: each carrier is switched
        on a uniform draw of up to this after the one before it (keyed by the seed and
        its place in the order). `start`: the shared start pose, or one per carrier."""
        self.to_join = carriers
        self.stuck_ns = stuck_ns
        self.rescue_delay_ns = rescue_delay_ns
        delays = NoiseSource(seed, stream_id("operator.join"), (1.0,))
        self.join_delays = tuple(
            round(delays.uniform(k)[0] * join_delay_ns) if join_delay_ns else 0
            for k in range(len(carriers))
        )
        """How long after the carrier before it (or the start) each is switched on, at least."""
        self.last_join_ns = 0
        schedule: list[tuple[int, str, str]] = []
        for fault in faults:
            schedule.append((round(fault.at_s * _S), fault.carrier, fault.kind))
            if fault.for_s is not None:
                back = round((fault.at_s + fault.for_s) * _S)
                schedule.append((back, fault.carrier, "reconnect"))
        self.faults = tuple(sorted(schedule, key=lambda f: f[0]))  # stable: file order at a tie
        """(ns after the protocol's start, carrier, kind) of each scheduled fault."""
        self.faults_done = 0
        """How many of `faults` the log holds (counted as they are folded)."""
        self._recorded: dict[int, list[Event]] | None = None
        if recorded is not None:
            # A counterfactual: switch carriers on (and inject faults) as recorded.
            self._recorded = {}
            for event in recorded:
                self._recorded.setdefault(event.t_ns, []).append(event)
        self.rescue = rescue
        self.goal: dict[str, bool] = {}
        self.still_since: dict[str, tuple[int, float, float]] = {}
        """Carrier -> (since when, x, y) it has stayed within 5 cm of (x, y)."""
        self.starts = (start,) * len(carriers) if isinstance(start, Pose2D) else tuple(start)
        if len(self.starts) != len(carriers):
            raise ValueError(f"{len(self.starts)} start poses for {len(carriers)} carriers")
        self.clearance = CLEAR_DISTANCE if len(set(self.starts)) <= 1 else OWN_CLEARANCE
        self.duration_ns = duration_ns
        self.joined: list[str] = []
        self.states: dict[str, CarrierStateName] = {}
        self.xy: dict[str, tuple[float, float]] = {}
        self.all_joined_ns: int | None = None
        self.offline: set[str] = set()
        """Carriers whose link is down: they do not move, and are not stuck."""

    @property
    def end_ns(self) -> int:
        """When the run ends: the protocol's duration after the last carrier joined."""
        start = JOIN_LIMIT_NS if self.all_joined_ns is None else self.all_joined_ns
        return start + self.duration_ns

    def summary(self) -> str:
        """How many carriers were switched on, for the run's end."""
        return f"{len(self.joined)} of {len(self.to_join)} carriers switched on"

    @applies
    def _joined(self, event: CarrierJoined) -> None:
        self.joined.append(event.carrier)
        self.last_join_ns = event.t_ns
        self.states[event.carrier] = "STARTUP"
        self.xy[event.carrier] = (event.x, event.y)
        if len(self.joined) == len(self.to_join):
            self.all_joined_ns = event.t_ns

    @applies
    def _pose(self, event: Pose) -> None:
        cid = event.carrier
        self.xy[cid] = (event.x, event.y)
        since = self.still_since.get(cid)
        if since is None or math.hypot(event.x - since[1], event.y - since[2]) > _MOVED:
            self.still_since[cid] = (event.t_ns, event.x, event.y)

    @applies
    def _goal(self, event: GoalSet) -> None:
        self.goal[event.carrier] = True
        self.still_since.pop(event.carrier, None)

    @applies
    def _fault(self, event: FaultInjected) -> None:
        if event.kind == "disconnect":
            self.offline.add(event.target)  # not stuck: switched off, no one lifts it
        elif event.kind == "reconnect":
            self.offline.discard(event.target)
            self.still_since.pop(event.target, None)
        if event.kind == "moved_clear":
            self.still_since.pop(event.target, None)  # its clock starts again where it lands
        elif event.source == FAULTS:
            self.faults_done += 1

    @applies
    def _reached(self, event: GoalReached) -> None:
        self.goal[event.carrier] = False

    @applies
    def _state(self, event: StateChanged) -> None:
        if event.source in self.states:
            self.states[event.source] = carrier_state(event.new)

    def tick(self, t_ns: int) -> Emitted:
        """Inject the faults due; lift a stuck carrier clear; switch the next carrier on when
        the start pose is clear."""
        faults = self._faults_due(t_ns) if self.faults_done < len(self.faults) else ()
        acts = self._act(t_ns)
        return (*faults, *acts) if faults else acts

    def _act(self, t_ns: int) -> Emitted:
        if self.rescue:
            for cid in sorted(self.still_since):
                if cid in self.offline:
                    continue
                since = self.still_since[cid][0]
                if self.goal.get(cid) and t_ns - since >= self.stuck_ns + self.rescue_delay_ns:
                    return self._lift(t_ns, cid)
        return self._join(t_ns)

    def _faults_due(self, t_ns: int) -> list[Event]:
        start_ns = self.end_ns - self.duration_ns  # the protocol's start, as far as known
        out: list[Event] = []
        for offset_ns, carrier, kind in self.faults[self.faults_done :]:
            if start_ns + offset_ns > t_ns:
                break
            detail = f"scheduled {offset_ns / _S:g} s after the protocol's start"
            out.append(
                FaultInjected(t_ns=t_ns, source=FAULTS, target=carrier, kind=kind, detail=detail)
            )
        return out

    def _lift(self, t_ns: int, cid: str) -> Emitted:
        x, y = self.xy[cid]
        others = [xy for c, xy in self.xy.items() if c != cid]
        # Somewhere else: lifted onto the spot it is stuck on, a carrier stays stuck and is
        # lifted again every 20 s (20 "unable to move" in one 3-carrier run).
        # The nearest spot far enough and with nobody within 0.8 m: the spots nearest first
        # (the order `min` would rank them in), each checked against the others until one
        # is free, instead of every spot against every carrier.
        ranked = sorted((math.hypot(s[0] - x, s[1] - y), s) for s in self.rescue)
        spot = next(
            (
                s
                for gap, s in ranked
                if gap >= LIFT_MIN
                and all(math.hypot(s[0] - ox, s[1] - oy) > 0.8 for ox, oy in others)
            ),
            None,
        )
        if spot is None:
            return ()
        note = f"stuck {self.stuck_ns // _S} s at ({x:.2f}, {y:.2f}); moved clear"
        if self.rescue_delay_ns:
            note += f" {self.rescue_delay_ns / _S:g} s later"
        return (
            FaultInjected(t_ns=t_ns, source=self.name, target=cid, kind="moved_clear", detail=note),
            Pose(t_ns=t_ns, source=self.name, carrier=cid, x=spot[0], y=spot[1], theta=0.0),
        )

    def _join(self, t_ns: int) -> Emitted:
        if self._recorded is not None:
            return self._recorded.get(t_ns, ())
        if len(self.joined) == len(self.to_join) or t_ns >= JOIN_LIMIT_NS:
            return ()
        if self.joined and self.states[self.joined[-1]] == "STARTUP":
            return ()
        if t_ns < self.last_join_ns + self.join_delays[len(self.joined)]:
            return ()
        s = self.starts[len(self.joined)]
        for x, y in self.xy.values():
            if math.hypot(x - s.x, y - s.y) < self.clearance:
                return ()
        carrier = self.to_join[len(self.joined)]
        return (
            CarrierJoined(
                t_ns=t_ns, source=self.name, carrier=carrier, x=s.x, y=s.y, theta=s.theta
            ),
        )
