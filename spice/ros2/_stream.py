"""Pass 2 of an import: every message that is not a control message, streamed in bag order.

Each message becomes `Pose`s (`/tf`), `PlanEmitted`s (`/planned_paths`),
the events of SPICE's own topics (`spice.ros2.sim_topics`: `Contact`,
`FaultInjected` and the `Pose` a lift set, `PlanFailed`) or a `RawMessage`,
and is counted; the control events (pass 1, already on the run clock) are
merged in by time, first at equal times. One stream in bag order keeps the
order the exporter wrote at equal times (a lift's pose right after its fault,
a contact after the poses of its tick). Before an agent's first event a
`Registered` is written, and before a carrier's first pose a `CarrierJoined`
at that pose.
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from typing import Any

from spice.events import (
    CarrierJoined,
    Event,
    PlanEmitted,
    Pose,
    RawMessage,
    RecordedTaskData,
    RecordedTransition,
    Registered,
)
from spice.log import LogWriter
from spice.progress import progress as progress_bar
from spice.ros2.bag import Bag
from spice.ros2.markers import Marker, decode_markers
from spice.ros2.markers import from_message as markers_from_message
from spice.ros2.paths import plans_of
from spice.ros2.report import TopicCounts
from spice.ros2.sim_topics import events_of, parties
from spice.ros2.states import CARRIER
from spice.ros2.tf import TfTree, Transform, base_robot, decode_tf, from_message, yaw

__all__ = ["Stream"]

_NEVER = 1 << 63
_BATCH = 4096


class Stream:
    """Writes one import's events to `log`; the run clock is bag time minus `t0`."""

    def __init__(
        self,
        log: LogWriter,
        bag: Bag,
        store: Any,
        roles: list[str],
        counts: list[TopicCounts],
        *,
        t0: int,
        kinds: dict[str, str],
        wanted: set[str] | None,
        fast_tf: bool,
        planner: str,
        fast_markers: bool = False,
    ) -> None:
        self.log, self.bag, self.store, self.roles, self.counts = log, bag, store, roles, counts
        self.t0, self.kinds, self.wanted, self.planner = t0, kinds, wanted, planner
        self.decode: Callable[[bytes], list[Transform]] = (
            decode_tf if fast_tf else self._decode_tf_with_store
        )
        self.fast_markers = fast_markers
        self.tree = TfTree()
        self.registered: set[str] = set()
        self.raw_types: set[str] = set()
        self._frames: dict[str, str | None] = {}  # child frame -> carrier, None: not a pose
        self._plans: dict[str, tuple[str, int, tuple[Any, ...]]] = {}
        self._lifted: dict[str, int] = {}
        """Carrier -> run time of a lift whose pose a `Fault` gave (its `/tf` maps to nothing)."""
        self._pending: list[Event] = []
        self._next = 0
        self._next_t = _NEVER

    # -- pass 2 --------------------------------------------------------------

    def run(self, control: list[Event], start: int, *, progress: bool) -> None:
        """Stream the bag's other messages from bag time `start`, merging `control` in."""
        self._pending, self._next = control, 0
        self._next_t = control[0].t_ns if control else _NEVER
        roles, counts, t0 = self.roles, self.counts, self.t0
        wanted = [i for i, r in enumerate(roles) if r not in ("state", "task", "tf_static")]
        bar = progress_bar(
            total=self.bag.message_count(),
            desc="import",
            unit="msg",
            file=sys.stderr,
            disable=not progress,
            leave=False,
        )
        done = 0
        with bar:
            for i, t, data in self.bag.messages(wanted) if wanted else ():
                done += 1
                if done == _BATCH:
                    bar.update(done)
                    done = 0
                if t < start:
                    counts[i].skipped += 1
                    continue
                role = roles[i]
                if role == "tf":
                    self._tf(i, t - t0, data)
                elif role == "paths":
                    self._paths(i, t - t0, data)
                elif role in ("contacts", "faults", "plan_failed"):
                    self._sim(i, t - t0, data)
                else:
                    counts[i].raw += 1
                    self.write(
                        self.raw(
                            t - t0, i, data, "unknown type" if role == "unknown" else "unmapped"
                        )
                    )
            bar.update(done)
        self.flush(_NEVER - 1)

    def load_static(self, data: bytes) -> bool:
        """Take the transforms of a `/tf_static` message into the tree; False if undecodable."""
        try:
            transforms = self.decode(data)
        except ValueError:
            return False
        for tf in transforms:
            self.tree.set(tf)
        return True

    def decode_markers(self, data: bytes, msgtype: str) -> list[Marker]:
        """The markers of a MarkerArray: by `decode_markers` where the store's types are
        Humble's, else by the store."""
        if self.fast_markers:
            return decode_markers(data)
        return markers_from_message(self.store.deserialize_cdr(data, msgtype))

    # -- writing -------------------------------------------------------------

    def write(self, event: Event) -> None:
        """Write one event after every control event at or before its time."""
        if event.t_ns >= self._next_t:
            self.flush(event.t_ns)
        self.log.write(event)

    def flush(self, t: int) -> None:
        """Write the control events at or before run time `t`."""
        pending, n = self._pending, self._next
        while n < len(pending) and pending[n].t_ns <= t:
            e = pending[n]
            agent = (
                e.agent
                if isinstance(e, RecordedTransition)
                else e.carrier
                if isinstance(e, RecordedTaskData)
                else None
            )
            if agent is not None and agent not in self.registered:
                self._register(e.t_ns, agent)
            self.log.write(e)
            n += 1
        self._next = n
        self._next_t = pending[n].t_ns if n < len(pending) else _NEVER

    def raw(self, t_ns: int, i: int, data: bytes, reason: str) -> RawMessage:
        """A message kept as it was."""
        topic = self.bag.topics[i]
        if reason != "unknown type":
            self.raw_types.add(topic.msgtype)
        return RawMessage(
            t_ns=t_ns,
            source="rosbag2",
            ros_topic=topic.name,
            msgtype=topic.msgtype,
            data=bytes(data),
            reason=reason,
        )

    def _register(self, t_ns: int, agent: str) -> None:
        self.registered.add(agent)
        kind = self.kinds.setdefault(agent, CARRIER)
        self.log.write(Registered(t_ns=t_ns, source="import", agent=agent, kind=kind))

    # -- /tf and /planned_paths ----------------------------------------------

    def _tf(self, i: int, t: int, data: bytes) -> None:
        counts = self.counts[i]
        try:
            transforms = self.decode(data)
        except ValueError:
            counts.unreadable += 1
            self.write(self.raw(t, i, data, "undecodable"))
            return
        tree, frames = self.tree, self._frames
        poses = other = excluded = 0
        for tf in transforms:
            child = tree.set(tf)
            carrier = frames.get(child, "")
            if carrier == "":
                carrier = frames[child] = self._carrier_of_frame(child)
            if carrier is None:
                other += 1
                continue
            if self.wanted is not None and carrier not in self.wanted:
                excluded += 1
                continue
            pose = tree.in_map(child)
            if pose is None:
                other += 1
                continue
            if self._lifted and self._lifted.pop(carrier, None) == t:
                poses += 1  # the lift's pose: its `Fault` gave it, with the operator as source
                continue
            x, y, _, qx, qy, qz, qw = pose
            event = Pose(t_ns=t, source="tf", carrier=carrier, x=x, y=y, theta=yaw(qx, qy, qz, qw))
            if carrier not in self.registered:
                self.flush(t)
                self._register(t, carrier)
                self.log.write(
                    CarrierJoined(
                        t_ns=t, source="import", carrier=carrier, x=x, y=y, theta=event.theta
                    )
                )
            self.write(event)
            poses += 1
        if other:
            counts.raw += 1
            self.write(self.raw(t, i, data, "partly mapped" if poses else "unmapped"))
        elif poses:
            counts.mapped += 1
        elif excluded:
            counts.skipped += 1
        else:  # an empty TFMessage: nothing to map, kept as it was
            counts.raw += 1
            self.write(self.raw(t, i, data, "unmapped"))

    def _carrier_of_frame(self, frame: str) -> str | None:
        robot = base_robot(frame)
        if robot is None:
            return None
        known = self._known(robot)
        if known is not None:
            return known if self.kinds[known] == CARRIER else None
        return robot

    def _known(self, name: str) -> str | None:
        if name in self.kinds:
            return name
        lower = name.lower()
        return next((a for a in self.kinds if a.lower() == lower), None)

    def _paths(self, i: int, t: int, data: bytes) -> None:
        counts = self.counts[i]
        try:
            markers = self.decode_markers(data, self.bag.topics[i].msgtype)
        except Exception:  # ValueError, rosbags' SerdeError and whatever the bytes make it raise
            counts.unreadable += 1
            self.write(self.raw(t, i, data, "undecodable"))
            return

        def carrier_of(ns: str) -> str | None:
            known = self._known(ns)
            return known if known is not None and self.kinds[known] == CARRIER else None

        plans, every = plans_of(markers, carrier_of, self.planner)
        made = 0
        for carrier, planner, step, waypoints in plans:
            if self.wanted is not None and carrier not in self.wanted:
                continue
            if self._plans.get(carrier) == (planner, step, waypoints):
                continue
            self._plans[carrier] = (planner, step, waypoints)
            self.write(
                PlanEmitted(
                    t_ns=t,
                    source="planned_paths",
                    carrier=carrier,
                    planner=planner,
                    start_step=step,
                    waypoints=waypoints,
                )
            )
            made += 1
        if every and markers:
            counts.mapped += 1
        else:
            counts.raw += 1
            self.write(self.raw(t, i, data, "partly mapped" if made else "unmapped"))

    # -- SPICE's own topics ---------------------------------------------------

    def _sim(self, i: int, t: int, data: bytes) -> None:
        """A `spice_sim_msgs` message: its events, unless `--robots` leaves a carrier out."""
        msgtype = self.bag.topics[i].msgtype
        try:
            events = events_of(msgtype, self.store.deserialize_cdr(data, msgtype), t)
        except Exception:  # rosbags' SerdeError and whatever the bytes make it raise
            self.counts[i].unreadable += 1
            self.write(self.raw(t, i, data, "undecodable"))
            return
        if any(self._left_out(party) for e in events for party in parties(e)):
            self.counts[i].skipped += 1
            return
        for event in events:
            if isinstance(event, Pose):
                if event.carrier not in self.registered:
                    continue  # no pose yet to be lifted from: its `/tf` gives the first one
                self._lifted[event.carrier] = t
            self.write(event)
        self.counts[i].mapped += 1

    def _left_out(self, agent: str) -> bool:
        """Whether `agent` is a carrier `--robots` leaves out."""
        if self.wanted is None or agent in self.wanted:
            return False
        known = self._known(agent)
        return known is not None and self.kinds[known] == CARRIER

    def _decode_tf_with_store(self, data: bytes) -> list[Transform]:
        try:
            return from_message(self.store.deserialize_cdr(data, "tf2_msgs/msg/TFMessage"))
        except Exception as err:  # rosbags' SerdeError and whatever the bytes make it raise
            raise ValueError(str(err)) from err
