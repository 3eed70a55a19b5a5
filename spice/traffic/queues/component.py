"""Dynamic queue points in the live system (report 3.5 and 4.5.2, strategy `fpsp-dq`).

Every workstation's queue points move in their potential fields
(`spice.traffic.queues.dynamic`): pulled towards its entry, pushed away from
walls, gantries, the other queue points, carriers not headed to this
workstation and their planned paths. The component steps all of them at
3 Hz (the report's rate for moving repulsors; the static part of the field
is computed once) and logs every point that moved as a `QueueMoved`; the
workstations hand out points where they are now, and enqueued carriers
follow theirs.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from spice.events import (
    CarrierArrived,
    Event,
    GoalReached,
    PlanEmitted,
    QueueAssigned,
    QueueMoved,
    QueueReleased,
    WorkstationAssigned,
)
from spice.floor import Pose2D
from spice.kernel.component import Emitted, applies
from spice.kernel.positions import TracksPositions
from spice.sim.localisation import Localiser
from spice.traffic.queues.dynamic import QueueFloor
from spice.traffic.queues.lab_field import LabQueueFloor
from spice.traffic.queues.traffic import PathPieces, Traffic, path_pieces

__all__ = ["UPDATE_PERIOD_NS", "DynamicQueues"]

#: Report 4.5.2: dynamic repulsors (carriers, their paths) are updated at 3 Hz.
UPDATE_PERIOD_NS = 300_000_000
#: A point that moved less than this is not logged again (the field is noisy at the cell).
_MOVED = 0.02


_LanesKey = tuple[tuple[tuple[str, PathPieces], ...], tuple[tuple[str, str], ...]]


def _same(a: _LanesKey, b: _LanesKey) -> bool:
    """Whether two keys name the same paths (the very objects, kept alive by the memo)."""
    (pa, ha), (pb, hb) = a, b
    return (
        ha == hb
        and len(pa) == len(pb)
        and all(x[0] == y[0] and x[1] is y[1] for x, y in zip(pa, pb, strict=True))
    )


@dataclass(frozen=True)
class _Layout:
    """Where each point of the floor's order is: `slots[n]` is (workstation, slot) of point
    n, `group[n]` its workstation's index; events go out by workstation id, then slot."""

    slots: tuple[tuple[str, int], ...]
    group: npt.NDArray[np.int64]
    emit_order: tuple[int, ...]

    @classmethod
    def of(cls, points: Mapping[str, list[Pose2D]]) -> _Layout:
        slots = tuple((ws, slot) for ws, pts in points.items() for slot in range(len(pts)))
        group = np.array([g for g, pts in enumerate(points.values()) for _ in pts], dtype=np.int64)
        return cls(slots, group, tuple(sorted(range(len(slots)), key=lambda n: slots[n])))


class DynamicQueues(TracksPositions):
    """The queue position managers of all workstations; source id `queues`."""

    name = "queues"
    memos = ("_pieces", "_layout", "_lanes")

    def __init__(self, floor: QueueFloor | LabQueueFloor, seen: Localiser | None = None) -> None:
        """`floor`: the report's fields (`QueueFloor`, stepped at 3 Hz) or the lab's code
        (`LabQueueFloor`, whose points move every 1.2 s)."""
        super().__init__(seen)
        self.floor = floor
        self.period_ns = floor.period_ns if isinstance(floor, LabQueueFloor) else UPDATE_PERIOD_NS
        self.queued: dict[tuple[str, int], str] = {}
        """(workstation, slot) -> the carrier holding that point."""
        self.points: dict[str, list[Pose2D]] = {
            ws: list(points) for ws, points in floor.initial_points().items()
        }
        self.paths: dict[str, tuple[tuple[float, float], ...]] = {}
        self.headed: dict[str, str] = {}
        self._announced = False
        self._pieces: dict[str, tuple[tuple[tuple[float, float], ...], PathPieces]] = {}
        """carrier -> (path, its segments): cut once per plan, not once per update."""
        self._layout: _Layout | None = None
        self._lanes: tuple[_LanesKey, Traffic] | None = None

    def forget(self) -> None:
        """Drop the paths cut into segments so far, and the points' layout."""
        self._pieces = {}
        self._layout = None
        self._lanes = None

    @applies
    def _plan(self, event: PlanEmitted) -> None:
        self.paths[event.carrier] = tuple((w.x, w.y) for w in event.waypoints)

    @applies
    def _reached(self, event: GoalReached) -> None:
        self.paths.pop(event.carrier, None)

    @applies
    def _headed(self, event: WorkstationAssigned) -> None:
        self.headed[event.carrier] = event.workstation

    @applies
    def _left(self, event: CarrierArrived) -> None:
        if event.at == "exit":
            self.headed.pop(event.carrier, None)

    @applies
    def _queued(self, event: QueueAssigned) -> None:
        self._release(event.carrier)
        self.queued[(event.workstation, event.slot)] = event.carrier

    @applies
    def _released(self, event: QueueReleased) -> None:
        self._release(event.carrier)

    def _release(self, carrier: str) -> None:
        for key in [k for k, c in self.queued.items() if c == carrier]:
            del self.queued[key]

    @applies
    def _moved(self, event: QueueMoved) -> None:
        self.points[event.workstation][event.slot] = Pose2D(event.x, event.y, event.theta)
        self._announced = True

    def tick(self, t_ns: int) -> Emitted:
        """Step every queue point at 3 Hz (the lab's: 1.2 s); a `QueueMoved` for each that
        moved."""
        if self._announced and t_ns % self.period_ns:
            return ()
        if not self._announced:
            return self._all(t_ns, self.points)
        xy = dict(sorted(self.xy.items()))
        dt = self.period_ns / 1e9
        if isinstance(self.floor, LabQueueFloor):
            paths = {c: np.asarray(p) for c, p in sorted(self.paths.items()) if len(p) > 1}
            moved = self.floor.step(
                self.points, dt, xy, paths, queued=dict(sorted(self.queued.items()))
            )
            out: list[Event] = []
            for ws in sorted(moved):
                for slot, (old, new) in enumerate(zip(self.points[ws], moved[ws], strict=True)):
                    if abs(new.x - old.x) + abs(new.y - old.y) >= _MOVED:
                        out.append(self._event(t_ns, ws, slot, new))
            return out
        pieces = {c: self._cut(c, p) for c, p in sorted(self.paths.items()) if len(p) > 1}
        floor = self.floor
        traffic = floor.carrier_traffic(self._lanes_of(floor, pieces), xy, self.headed)
        before = np.array(
            [(p.x, p.y) for points in self.points.values() for p in points], dtype=np.float64
        )
        layout = self._layout or _Layout.of(self.points)
        self._layout = layout
        after = self.floor.advance(before, layout.group, dt, traffic)
        step = np.abs(after - before).sum(axis=1).tolist()
        out = []
        for n in layout.emit_order:
            if step[n] >= _MOVED:
                ws, slot = layout.slots[n]
                pose = self.floor.fields[ws].facing(float(after[n, 0]), float(after[n, 1]))
                out.append(self._event(t_ns, ws, slot, pose))
        return out

    def _lanes_of(self, floor: QueueFloor, pieces: dict[str, PathPieces]) -> Traffic:
        """The paths' part of the update's traffic, made again only when a plan or a
        carrier's workstation changed."""
        key = (tuple(pieces.items()), tuple(sorted(self.headed.items())))
        cached = self._lanes
        if cached is not None and _same(cached[0], key):
            return cached[1]
        lanes = floor.path_traffic(pieces, self.headed)
        self._lanes = (key, lanes)
        return lanes

    def _cut(self, carrier: str, path: tuple[tuple[float, float], ...]) -> PathPieces:
        cached = self._pieces.get(carrier)
        if cached is None or cached[0] is not path:
            cached = (path, path_pieces(path))
            self._pieces[carrier] = cached
        return cached[1]

    def _all(self, t_ns: int, points: Mapping[str, list[Pose2D]]) -> list[Event]:
        """Where every point starts, so the log holds the whole field's output."""
        return [
            self._event(t_ns, ws, slot, p)
            for ws in sorted(points)
            for slot, p in enumerate(points[ws])
        ]

    def _event(self, t_ns: int, ws: str, slot: int, p: Pose2D) -> QueueMoved:
        return QueueMoved(
            t_ns=t_ns, source=self.name, workstation=ws, slot=slot, x=p.x, y=p.y, theta=p.theta
        )
