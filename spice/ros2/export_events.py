"""The fold from a run's events to the messages the PolyBot stack would have published.

`Translator.messages(event)` takes the events of a run in log order and
returns the ROS 2 messages each one stands for (none for most); it keeps
only what the messages need from earlier events (each carrier's task and
when it started, when it was given its queue slot, its last pose). What a
message cannot carry is counted, never dropped unseen:

- `Pose` -> `/tf`: `map` -> `<carrier>_base_link` (`v`, `omega` have no field);
- `StateChanged` -> `/<agent>/robot_state_transition_event`: old and new state,
  the agent's id and type (`reason` has no field);
- `TaskAssigned` -> `/task_data` `Task_start` (`variant`, `stages` have no field);
- `QueueAssigned` -> `Enqueue_start` (the workstation, slot and pose have no field);
- `CarrierCalled` -> `Enqueue_done`, `total_time` whole seconds since `Enqueue_start`
  (no workstation field: `spice import` recovers it from the state sequences);
- `TaskCompleted` -> `Task_done`, `total_time` whole seconds since `Task_start`
  (`variant`, `steps` have no field);
- `TaskAborted` -> `Error`, `total_time` 0 (RECORDINGS.md gives it no meaning);
- `PlanEmitted` -> `/planned_paths`: a line strip per plan, namespace the
  carrier, text the planner and start step (what `spice import` reads back);
  and `/<carrier>/plan`: a `nav_msgs/msg/Path` of the same waypoints, as a
  Nav2 planner publishes it, each pose facing along the path (the planner and
  start step have no field there);
- `Contact`, `FaultInjected`, `PlanFailed` -> `/spice/contacts`, `/spice/faults`,
  `/spice/plan_failed`: SPICE's own `spice_sim_msgs` (`spice.ros2.sim_topics`), for
  what the lab's topics do not carry. The operator's lift (a fault, then at the
  same time its target's `Pose` from the same source) is one `Fault` with the
  pose, written before the lift's `/tf`; a fault is held until the next event
  shows whether a lift follows.

`total_time` is cut to whole seconds (towards zero) as the real stack's
integer field holds it; `task_id` is a uint8 there, so ids from 256 on wrap
(counted in `wrapped_task_ids`); pairing a completion with its start goes by
carrier and id, which a wrap does not confuse. Every other event type has no
message in the recordings (nor in `spice_sim_msgs`) and is counted in `not_exported`.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from spice.events import (
    CarrierCalled,
    Contact,
    Event,
    FaultInjected,
    PlanEmitted,
    PlanFailed,
    Pose,
    QueueAssigned,
    Registered,
    StateChanged,
    TaskAborted,
    TaskAssigned,
    TaskCompleted,
)
from spice.ros2 import export_messages as m
from spice.ros2 import sim_topics

__all__ = ["TASK_DATA", "TF", "Message", "Translator", "plan_topic", "transition_topic"]

TF = "/tf"
TASK_DATA = "/task_data"
PLANNED_PATHS = "/planned_paths"
_WORKSTATION_ONLY = frozenset({"READY_FOR_ROBOT", "ROBOT_ENTERING", "ROBOT_EXITING"})
_NS = 1_000_000_000
_INT32 = 2**31 - 1
#: Line colours of the carriers' plans, in the order carriers first plan (matplotlib's tab10).
_PALETTE = (
    (0.12, 0.47, 0.71),
    (1.00, 0.50, 0.05),
    (0.17, 0.63, 0.17),
    (0.84, 0.15, 0.16),
    (0.58, 0.40, 0.74),
    (0.55, 0.34, 0.29),
    (0.89, 0.47, 0.76),
    (0.50, 0.50, 0.50),
    (0.74, 0.74, 0.13),
    (0.09, 0.75, 0.81),
)


@dataclass(frozen=True, slots=True)
class Message:
    """One message for the bag: its topic, type, bag time (ns since the epoch) and body."""

    topic: str
    msgtype: str
    t_ns: int
    body: Any


def transition_topic(agent: str) -> str:
    """The topic an agent publishes its state transitions on."""
    return f"/{agent}/robot_state_transition_event"


def plan_topic(carrier: str) -> str:
    """The topic a carrier's plan is published on as a `nav_msgs/msg/Path`."""
    return f"/{carrier}/plan"


class Translator:
    """Events of one run, in log order, to ROS 2 messages; bag time = `base_ns` + `t_ns`.

    `kinds` names the agents known beforehand (from the scenario): `carrier`
    or a workstation type; `Registered` events add the rest.
    """

    def __init__(self, base_ns: int, kinds: Mapping[str, str] | None = None) -> None:
        self.base_ns = base_ns
        self.kinds: dict[str, str] = dict(kinds or {})
        self.not_exported: Counter[str] = Counter()
        """Event type name -> events without a message in the real recordings."""
        self.lost_fields: Counter[str] = Counter()
        """`Type.field` -> events whose non-empty field the message cannot carry."""
        self.wrapped_task_ids = 0
        self.last_pose: dict[str, tuple[int, float, float, float]] = {}
        """Carrier -> (t_ns, x, y, theta) of its latest pose."""
        self._task: dict[str, int] = {}
        self._started: dict[tuple[str, int], int] = {}
        self._queued: dict[str, int] = {}
        self._colors: dict[str, tuple[float, float, float]] = {}
        self._fault: FaultInjected | None = None
        """A fault not yet written: the next event may be the pose it set (a lift)."""

    def messages(self, event: Event) -> list[Message]:
        """The messages `event` stands for (after the events before it), after those of a
        held fault."""
        out: list[Message] = []
        if self._fault is not None:
            fault, self._fault = self._fault, None
            if sim_topics.is_lift(fault, event):
                assert isinstance(event, Pose)
                return [self._sim(fault, event), *self._on_pose(event)]
            out.append(self._sim(fault))
        handler = _HANDLERS.get(type(event))
        if handler is None:
            self.not_exported[type(event).__name__] += 1
            return out
        return out + handler(self, event)

    def closing(self, end_ns: int) -> list[Message]:
        """Each carrier's last pose on `/tf` at the run's end, where its last one was earlier.

        The robots publish their transforms every period until the recording
        stops; the simulator logs poses up to its last tick, and the run ends
        one period later. Without these the bag would end before the run.
        """
        held = [] if self._fault is None else [self._sim(self._fault)]
        self._fault = None
        frames = [
            (m.base_frame(c), x, y, theta)
            for c, (t, x, y, theta) in sorted(self.last_pose.items())
            if t < end_ns
        ]
        return held + [self._tf(end_ns, [frame]) for frame in frames]

    def _sim(
        self, event: Contact | FaultInjected | PlanFailed, lift: Pose | None = None
    ) -> Message:
        """The `spice_sim_msgs` message of an event (and of the pose a fault set)."""
        at = self.base_ns + event.t_ns
        made = sim_topics.message_of(event, at, lift)
        assert made is not None
        msgtype, body = made
        return Message(sim_topics.TOPICS[msgtype], msgtype, at, body)

    def _tf(self, t_ns: int, frames: list[tuple[str, float, float, float]]) -> Message:
        at = self.base_ns + t_ns
        return Message(TF, "tf2_msgs/msg/TFMessage", at, m.tf_message(at, frames))

    def _task_message(self, t_ns: int, state: str, carrier: str, task: int, total: int) -> Message:
        at = self.base_ns + t_ns
        body = m.task_data(at, state, carrier, task % 256, max(-_INT32, min(total, _INT32)))
        return Message(TASK_DATA, "spice_msgs/msg/TaskData", at, body)

    # -- one handler per event type ------------------------------------------

    def _on_pose(self, e: Pose) -> list[Message]:
        self.last_pose[e.carrier] = (e.t_ns, e.x, e.y, e.theta)
        if e.v or e.omega:
            self.lost_fields["Pose.v, Pose.omega"] += 1
        return [self._tf(e.t_ns, [(m.base_frame(e.carrier), e.x, e.y, e.theta)])]

    def _on_registered(self, e: Registered) -> list[Message]:
        self.kinds.setdefault(e.agent, e.kind)
        self.not_exported["Registered"] += 1
        return []

    def _on_state_changed(self, e: StateChanged) -> list[Message]:
        kind = self.kinds.get(e.source)
        if kind is None:
            workstation = {e.old, e.new} & _WORKSTATION_ONLY
            kind = "any" if workstation else "carrier"
        if e.reason:
            self.lost_fields["StateChanged.reason"] += 1
        at = self.base_ns + e.t_ns
        body = m.state_transition(e.source, kind, e.old, e.new)
        return [
            Message(transition_topic(e.source), "spice_msgs/msg/RobotStateTransition", at, body)
        ]

    def _on_task_assigned(self, e: TaskAssigned) -> list[Message]:
        self._task[e.carrier] = e.task_id
        self._started[e.carrier, e.task_id] = e.t_ns
        if e.task_id > 255:
            self.wrapped_task_ids += 1
        if e.variant or e.stages:
            self.lost_fields["TaskAssigned.variant, TaskAssigned.stages"] += 1
        return [self._task_message(e.t_ns, "Task_start", e.carrier, e.task_id, 0)]

    def _on_queue_assigned(self, e: QueueAssigned) -> list[Message]:
        self._queued[e.carrier] = e.t_ns
        self.lost_fields["QueueAssigned.workstation, .slot, .x, .y, .theta"] += 1
        task = self._task.get(e.carrier, 0)
        return [self._task_message(e.t_ns, "Enqueue_start", e.carrier, task, 0)]

    def _on_carrier_called(self, e: CarrierCalled) -> list[Message]:
        if e.workstation:
            self.lost_fields["CarrierCalled.workstation"] += 1
        since = self._queued.pop(e.carrier, e.t_ns)
        task = self._task.get(e.carrier, 0)
        total = (e.t_ns - since) // _NS
        return [self._task_message(e.t_ns, "Enqueue_done", e.carrier, task, total)]

    def _on_task_completed(self, e: TaskCompleted) -> list[Message]:
        if e.variant or e.steps:
            self.lost_fields["TaskCompleted.variant, TaskCompleted.steps"] += 1
        since = self._started.pop((e.carrier, e.task_id), e.t_ns)
        self._task.pop(e.carrier, None)
        total = (e.t_ns - since) // _NS
        return [self._task_message(e.t_ns, "Task_done", e.carrier, e.task_id, total)]

    def _on_task_aborted(self, e: TaskAborted) -> list[Message]:
        if e.variant or e.reason:
            self.lost_fields["TaskAborted.variant, TaskAborted.reason"] += 1
        self._started.pop((e.carrier, e.task_id), None)
        self._task.pop(e.carrier, None)
        self._queued.pop(e.carrier, None)
        return [self._task_message(e.t_ns, "Error", e.carrier, e.task_id, 0)]

    def _on_plan(self, e: PlanEmitted) -> list[Message]:
        color = self._colors.setdefault(e.carrier, _PALETTE[len(self._colors) % len(_PALETTE)])
        at = self.base_ns + e.t_ns
        points = [(w.x, w.y) for w in e.waypoints]
        text = f"{e.planner} {e.start_step}"
        markers = m.path_markers(at, e.carrier, points, color, text)
        # Before its first move the path faces the way the carrier does (0 before any pose).
        heading = self.last_pose.get(e.carrier, (0, 0.0, 0.0, 0.0))[3]
        path = m.nav_path(at, points, heading)
        return [
            Message(PLANNED_PATHS, "visualization_msgs/msg/MarkerArray", at, markers),
            Message(plan_topic(e.carrier), "nav_msgs/msg/Path", at, path),
        ]

    def _on_fault(self, e: FaultInjected) -> list[Message]:
        self._fault = e  # written with the next event: that may be the pose it set
        return []

    def _on_sim(self, e: Contact | PlanFailed) -> list[Message]:
        return [self._sim(e)]


_HANDLERS: dict[type[Event], Callable[[Translator, Any], list[Message]]] = {
    Pose: Translator._on_pose,
    Registered: Translator._on_registered,
    StateChanged: Translator._on_state_changed,
    TaskAssigned: Translator._on_task_assigned,
    QueueAssigned: Translator._on_queue_assigned,
    CarrierCalled: Translator._on_carrier_called,
    TaskCompleted: Translator._on_task_completed,
    TaskAborted: Translator._on_task_aborted,
    PlanEmitted: Translator._on_plan,
    Contact: Translator._on_sim,
    FaultInjected: Translator._on_fault,
    PlanFailed: Translator._on_sim,
}
