"""The viewer channels of a run log: what Foxglove draws, derived from the events as written.

A `ScenePainter` watches a `LogWriter` (it is the writer's observer) and writes,
beside the typed events, three channels of Foxglove's well-known types in JSON:

- `/scene/floor` (`foxglove.Grid`): the occupancy map, once, at the start;
- `/scene/tf` (`foxglove.FrameTransforms`): `map` -> each carrier's frame, one
  message per pose instant holding every carrier posed then (the pose rate), and
  `map` -> each queue point's frame (`queue/<workstation>/<slot>`) at the start and
  whenever it moves;
- `/scene/entities` (`foxglove.SceneUpdate`): the workstations with their gantry and
  state, the queue points, each carrier's footprint coloured by its state with its
  id (carriers and queue points are drawn in their own frames, so they move with
  their transforms and are sent once, a carrier again when its state changes: the
  dynamic queue points move 4,000 times in ten minutes), each carrier's current
  plan as a line, and errors (contacts, aborted tasks, lost agents) as red markers
  that fade after a while.

Nothing here feeds back into the run: the painter only reads events, so the
decisions, their digest and a replay are the same with or without it.
Messages are stamped with the log's clock origin plus run time, as the log times are.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import msgspec

from spice.events import (
    AgentLost,
    CarrierJoined,
    CarrierLeft,
    Contact,
    Event,
    GoalReached,
    PlanEmitted,
    Pose,
    QueueMoved,
    RunStarted,
    StateChanged,
    TaskAborted,
)
from spice.events.kinds import CARRIER_STATES
from spice.floor import CARRIER_RADIUS, OccupancyMap
from spice.scenario import Scenario, Workstation
from spice.scene import messages as m
from spice.scene.colours import STATE_COLOURS, UNKNOWN_STATE, rgba
from spice.scene.schemas import schema_bytes
from spice.scene.sink import SceneSink

__all__ = ["ENTITIES", "FLOOR", "FRAMES", "ScenePainter", "carrier_colour"]

FLOOR = "/scene/floor"
FRAMES = "/scene/tf"
ENTITIES = "/scene/entities"

_S = 1_000_000_000
#: How long an error marker stays on the floor.
_MARK_NS = 8 * _S
_CARRIER_HEIGHT = 0.15
_STATION: m.Colour = (0.95, 0.80, 0.42, 0.85)
_STATION_EDGE: m.Colour = (0.55, 0.42, 0.07, 1.0)
_QUEUE: m.Colour = (0.29, 0.44, 0.65, 0.45)
_ERROR: m.Colour = (0.85, 0.10, 0.10, 0.9)
_WHITE: m.Colour = (1.0, 1.0, 1.0, 1.0)
_STATE_RGBA: dict[str, m.Colour] = {state: rgba(c) for state, c in STATE_COLOURS.items()}
_UNKNOWN_RGBA: m.Colour = rgba(UNKNOWN_STATE)


def carrier_colour(state: str) -> m.Colour:
    """The colour a carrier in `state` is drawn in (`spice.scene.colours`; white for a
    state not in 3.3.1)."""
    return _STATE_RGBA.get(state, _UNKNOWN_RGBA)


class ScenePainter:
    """Write a run's viewer channels into `log` as its events go by (see the module).

    `log` is a `LogWriter` or any `SceneSink` (a live server's, `spice.live`).
    `scenario` is the floor the run stands on (its workstations as the run has
    them); without one, the floor and workstations are left out and carriers,
    plans and errors are still drawn.
    """

    def __init__(self, log: SceneSink, scenario: Scenario | None, omap: OccupancyMap | None):
        self._log = log
        self._origin = log.clock_origin_ns
        self._scenario = scenario
        self._map = omap
        self._encode = msgspec.json.Encoder().encode
        self._channels: dict[str, int] = {}
        self._stations = {s.id: s for s in scenario.workstations} if scenario else {}
        self._station_parts: dict[str, tuple[list[Any], list[Any], list[Any]]] = {}
        self._queue_frames: dict[tuple[str, int], str] = {}
        """Each queue point drawn so far: its frame's name."""
        self._states: dict[str, str] = {}
        self._where: dict[str, Pose | CarrierJoined] = {}
        """Each carrier's latest pose (or where it joined), for the error markers."""
        # What one instant changes, written as one message per channel when time moves on:
        # the transforms of the carriers posed then, and the entities replaced or deleted.
        self._instant = -1
        self._frames: dict[str, tuple[str, float, float, float]] = {}
        """The instant's transforms by frame: a frame's last place in an instant wins."""
        self._entities: dict[str, dict[str, Any]] = {}
        self._deletions: dict[str, dict[str, Any]] = {}
        self._marks = 0

    # -- LogObserver -------------------------------------------------------

    def observe(self, event: Event) -> None:
        """Draw what `event` changes, just before it is written."""
        if event.t_ns > self._instant:
            self._flush()
            self._instant = event.t_ns
        handler = _HANDLERS.get(type(event))
        if handler is not None:
            handler(self, event)

    def observe_all(self, events: Sequence[Event]) -> None:
        """`observe` each of `events` in turn, in one loop: a pose, nine events in ten, is
        handled inline (what a run in virtual time calls, a thousand events at a time)."""
        handlers, frames, where, states = _HANDLERS, self._frames, self._where, self._states
        for event in events:
            if event.t_ns > self._instant:
                self._flush()
                frames = self._frames
                self._instant = event.t_ns
            if type(event) is Pose and event.carrier in states:
                where[event.carrier] = event
                frames[event.carrier] = (event.carrier, event.x, event.y, event.theta)
                continue
            handler = handlers.get(type(event))
            if handler is not None:
                handler(self, event)

    def finish(self) -> None:
        """Write what the last instant changed."""
        self._flush()

    # -- handlers --------------------------------------------------------

    def _on_run_started(self, e: RunStarted) -> None:
        unix = self._unix(e.t_ns)
        if self._map is not None:
            self._write(FLOOR, "foxglove.Grid", e.t_ns, m.grid(self._map, unix))
        entities = []
        for station in self._stations.values():
            entities.append(self._station(unix, station, "STARTUP"))
            for slot, point in enumerate(station.geometry().queue_points):
                entities.append(self._queue_point(unix, station.id, slot))
                frame = self._queue_frame(station.id, slot)
                self._frames[frame] = (frame, point.x, point.y, point.theta)
        if entities:
            self._scene(e.t_ns, entities)

    def _on_pose(self, e: Pose) -> None:
        if e.carrier not in self._states:
            self._states[e.carrier] = "STARTUP"
            self._scene(e.t_ns, [self._carrier(self._unix(e.t_ns), e.carrier)])
        self._where[e.carrier] = e
        self._frames[e.carrier] = (e.carrier, e.x, e.y, e.theta)

    def _on_joined(self, e: CarrierJoined) -> None:
        self._where[e.carrier] = e
        if e.carrier not in self._states:
            self._states[e.carrier] = "STARTUP"
            self._scene(e.t_ns, [self._carrier(self._unix(e.t_ns), e.carrier)])

    def _on_state(self, e: StateChanged) -> None:
        unix = self._unix(e.t_ns)
        station = self._stations.get(e.source)
        if station is not None:
            self._scene(e.t_ns, [self._station(unix, station, e.new)])
        elif e.source in self._states or e.new in CARRIER_STATES:
            # A carrier's state may change before its first pose (a recording without joins).
            self._states[e.source] = e.new
            self._scene(e.t_ns, [self._carrier(unix, e.source)])

    def _on_plan(self, e: PlanEmitted) -> None:
        colour = carrier_colour(self._states.get(e.carrier, ""))
        points = m.turns([(w.x, w.y) for w in e.waypoints])
        plan = m.entity(
            self._unix(e.t_ns), "map", f"plan/{e.carrier}",
            metadata=[("carrier", e.carrier), ("planner", e.planner)],
            lines=[m.line(points, colour, thickness=0.03, z=0.02)],
        )  # fmt: skip
        self._scene(e.t_ns, [plan])

    def _on_goal_reached(self, e: GoalReached) -> None:
        self._scene(e.t_ns, [], [m.deletion(self._unix(e.t_ns), f"plan/{e.carrier}")])

    def _on_queue_moved(self, e: QueueMoved) -> None:
        if (e.workstation, e.slot) not in self._queue_frames:
            # A point no workstation of the floor has (a recording's): drawn when first seen.
            self._scene(e.t_ns, [self._queue_point(self._unix(e.t_ns), e.workstation, e.slot)])
        frame = self._queue_frame(e.workstation, e.slot)
        self._frames[frame] = (frame, e.x, e.y, e.theta)

    def _on_left(self, e: CarrierLeft) -> None:
        unix = self._unix(e.t_ns)
        gone = [m.deletion(unix, f"carrier/{e.carrier}"), m.deletion(unix, f"plan/{e.carrier}")]
        self._states.pop(e.carrier, None)
        self._scene(e.t_ns, [], gone)

    def _on_contact(self, e: Contact) -> None:
        self._mark(e.t_ns, e.a, f"contact {e.a} / {e.b}")

    def _on_aborted(self, e: TaskAborted) -> None:
        self._mark(e.t_ns, e.carrier, f"task {e.task_id} aborted: {e.reason}")

    def _on_lost(self, e: AgentLost) -> None:
        if e.agent in self._where:
            self._mark(e.t_ns, e.agent, f"{e.agent} lost")

    # -- entities --------------------------------------------------------

    def _carrier(self, unix: int, carrier: str) -> dict[str, Any]:
        state = self._states[carrier]
        colour = carrier_colour(state)
        return m.entity(
            unix, carrier, f"carrier/{carrier}",
            metadata=[("carrier", carrier), ("state", state)],
            cylinders=[m.cylinder(0.0, 0.0, CARRIER_RADIUS, _CARRIER_HEIGHT, colour)],
            arrows=[m.arrow(0.0, 0.0, 0.0, 0.3, _WHITE, z=_CARRIER_HEIGHT + 0.01)],
            texts=[m.text(0.0, 0.0, 0.45, f"{carrier}\n{state}", colour)],
        )  # fmt: skip

    def _station(self, unix: int, station: Workstation, state: str) -> dict[str, Any]:
        parts = self._station_parts.get(station.id)
        if parts is None:
            # A workstation changes state a few hundred times a run; its drawing never moves.
            geometry = station.geometry()
            corners = [(float(x), float(y)) for x, y in geometry.footprint]
            entry, out = geometry.entry, geometry.exit
            length = math.hypot(out.x - entry.x, out.y - entry.y)
            parts = self._station_parts[station.id] = (
                [m.line(corners, _STATION_EDGE, closed=True, thickness=0.04)],
                [m.cube(station.x, station.y, station.heading, (1.0, 1.0, 0.02), _STATION)],
                [m.arrow(entry.x, entry.y, entry.theta, length, _STATION_EDGE, z=0.03)],
            )
        lines, cubes, arrows = parts
        return m.entity(
            unix, "map", f"station/{station.id}",
            metadata=[("workstation", station.id), ("type", station.type), ("state", state)],
            lines=lines, cubes=cubes, arrows=arrows,
            texts=[m.text(station.x, station.y, 0.3, f"{station.id}\n{state}", _STATION_EDGE)],
        )  # fmt: skip

    def _queue_point(self, unix: int, station: str, slot: int) -> dict[str, Any]:
        frame = self._queue_frame(station, slot)
        return m.entity(
            unix, frame, frame,
            metadata=[("workstation", station), ("slot", str(slot))],
            cylinders=[m.cylinder(0.0, 0.0, CARRIER_RADIUS, 0.01, _QUEUE)],
            arrows=[m.arrow(0.0, 0.0, 0.0, 0.2, _QUEUE, z=0.02)],
        )  # fmt: skip

    def _queue_frame(self, station: str, slot: int) -> str:
        """The frame (and entity id) of a queue point: `queue/<workstation>/<slot>`."""
        name = self._queue_frames.get((station, slot))
        if name is None:
            name = self._queue_frames[station, slot] = f"queue/{station}/{slot}"
        return name

    def _mark(self, t_ns: int, carrier: str, words: str) -> None:
        where = self._where.get(carrier)
        if where is None:
            return
        x, y = where.x, where.y
        self._marks += 1
        mark = m.entity(
            self._unix(t_ns), "map", f"error/{self._marks}", lifetime_ns=_MARK_NS,
            metadata=[("carrier", carrier), ("what", words)],
            spheres=[m.sphere(x, y, 0.3, 0.12, _ERROR)],
            texts=[m.text(x, y, 0.6, words, _ERROR, size=12.0)],
        )  # fmt: skip
        self._scene(t_ns, [mark])

    # -- writing ---------------------------------------------------------

    def _unix(self, t_ns: int) -> int:
        return self._origin + t_ns

    def _flush(self) -> None:
        t = self._instant
        if self._frames:
            frames = m.frame_transforms(self._unix(t), list(self._frames.values()))
            self._write_bytes(FRAMES, "foxglove.FrameTransforms", t, frames)
            self._frames = {}
        if self._entities or self._deletions:
            # Foxglove applies an update's deletions before its entities.
            update = {"deletions": list(self._deletions.values()),
                      "entities": list(self._entities.values())}  # fmt: skip
            self._write(ENTITIES, "foxglove.SceneUpdate", t, update)
            self._entities, self._deletions = {}, {}

    def _scene(
        self, t_ns: int, entities: Sequence[dict[str, Any]], deletions: Sequence[Any] = ()
    ) -> None:
        """Replace `entities` and delete `deletions` (by id) at this instant, in this order."""
        for gone in deletions:
            self._entities.pop(gone["id"], None)  # made and deleted within the instant
            self._deletions[gone["id"]] = gone
        for entity in entities:
            self._entities.pop(entity["id"], None)  # the later one of an id wins
            self._entities[entity["id"]] = entity

    def _write(self, topic: str, schema: str, t_ns: int, message: dict[str, Any]) -> None:
        self._write_bytes(topic, schema, t_ns, self._encode(message))

    def _write_bytes(self, topic: str, schema: str, t_ns: int, data: bytes) -> None:
        channel = self._channels.get(topic)
        if channel is None:
            channel = self._channels[topic] = self._log.add_channel(
                topic, schema, schema_bytes(schema)
            )
        self._log.write_message(channel, t_ns, data)


_HANDLERS: dict[type[Event], Any] = {
    RunStarted: ScenePainter._on_run_started,
    Pose: ScenePainter._on_pose,
    CarrierJoined: ScenePainter._on_joined,
    StateChanged: ScenePainter._on_state,
    PlanEmitted: ScenePainter._on_plan,
    GoalReached: ScenePainter._on_goal_reached,
    QueueMoved: ScenePainter._on_queue_moved,
    CarrierLeft: ScenePainter._on_left,
    Contact: ScenePainter._on_contact,
    TaskAborted: ScenePainter._on_aborted,
    AgentLost: ScenePainter._on_lost,
}
