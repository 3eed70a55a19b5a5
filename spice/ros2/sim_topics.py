"""The topics of `spice_sim_msgs`: what a simulated run knows that the lab's topics do not carry.

The real recordings have no topic for the simulator's contacts, for the
operator's rescues (in the lab a lift is a jump of the carrier's `/tf`,
nothing says why) or for a planner's answer "no path for now"; the error
taxonomy (`spice.analysis.taxonomy`) reads all three. A bag written by
`spice export --rosbag2` carries them on SPICE's own topics, both ways here:

| topic | type | event |
|---|---|---|
| `/spice/contacts` | `spice_sim_msgs/msg/Contact` | `Contact` |
| `/spice/faults` | `spice_sim_msgs/msg/Fault` | `FaultInjected` (+ the `Pose` it set) |
| `/spice/plan_failed` | `spice_sim_msgs/msg/PlanFailed` | `PlanFailed` |

Every message names the component that emitted the event (`source`): the
taxonomy tells the operator's lift `Pose` from the simulator's by it. A lift
(the operator's `FaultInjected` kind `moved_clear`, then at the same time the
`Pose` it put the carrier at) is one `Fault` with `has_pose`; the exporter
still writes the lift's pose on `/tf` too, as a robot lifted in the lab
would show, and the importer maps that one transform to nothing (the `Fault`
gave the pose already). A recording without these topics imports as before.
"""

from __future__ import annotations

from typing import Any

from spice.events import Contact, Event, FaultInjected, PlanFailed, Pose
from spice.ros2.types import typestore

__all__ = [
    "CONTACT",
    "FAULT",
    "PLAN_FAILED",
    "ROLES",
    "TOPICS",
    "events_of",
    "is_lift",
    "message_of",
    "parties",
]

CONTACT = "spice_sim_msgs/msg/Contact"
FAULT = "spice_sim_msgs/msg/Fault"
PLAN_FAILED = "spice_sim_msgs/msg/PlanFailed"
#: Message type -> the topic `spice export` writes it on.
TOPICS = {CONTACT: "/spice/contacts", FAULT: "/spice/faults", PLAN_FAILED: "/spice/plan_failed"}
#: Message type -> the importer's role for its topics.
ROLES = {CONTACT: "contacts", FAULT: "faults", PLAN_FAILED: "plan_failed"}
#: The source of an event whose message names none (a bag not written by `spice export`).
_DEFAULT_SOURCE = {CONTACT: "contacts", FAULT: "faults", PLAN_FAILED: "plan_failed"}
_NS = 1_000_000_000


def is_lift(fault: FaultInjected, event: Event) -> bool:
    """Whether `event`, logged right after `fault`, is the pose the fault set: its
    target's `Pose` from the fault's own source at the same time (the operator's lift)."""
    return (
        isinstance(event, Pose)
        and event.t_ns == fault.t_ns
        and event.carrier == fault.target
        and event.source == fault.source
    )


def message_of(event: Event, at_ns: int, lift: Pose | None = None) -> tuple[str, Any] | None:
    """(type, message) for a `Contact`, `FaultInjected` (with the `lift` it set) or
    `PlanFailed` at bag time `at_ns`; None for any other event."""
    t = typestore().types
    sec, nanosec = divmod(at_ns, _NS)
    stamp = t["builtin_interfaces/msg/Time"](sec=sec, nanosec=nanosec)
    if isinstance(event, Contact):
        body = t[CONTACT](
            stamp=stamp,
            source=event.source,
            a=event.a,
            b=event.b,
            relative_speed=event.relative_speed,
            a_can_escape=event.a_can_escape,
            b_can_escape=event.b_can_escape,
        )
        return CONTACT, body
    if isinstance(event, FaultInjected):
        x, y, theta = (lift.x, lift.y, lift.theta) if lift is not None else (0.0, 0.0, 0.0)
        body = t[FAULT](
            stamp=stamp,
            source=event.source,
            target=event.target,
            kind=event.kind,
            detail=event.detail,
            has_pose=lift is not None,
            x=x,
            y=y,
            theta=theta,
        )
        return FAULT, body
    if isinstance(event, PlanFailed):
        body = t[PLAN_FAILED](
            stamp=stamp,
            source=event.source,
            carrier=event.carrier,
            planner=event.planner,
            reason=event.reason,
        )
        return PLAN_FAILED, body
    return None


def events_of(msgtype: str, body: Any, t_ns: int) -> list[Event]:
    """The events one message stands for, at run time `t_ns`: a `Contact`, a `PlanFailed`,
    or a `FaultInjected` followed (with `has_pose`) by the `Pose` it set."""
    source = body.source or _DEFAULT_SOURCE[msgtype]
    if msgtype == CONTACT:
        contact = Contact(
            t_ns=t_ns,
            source=source,
            a=body.a,
            b=body.b,
            relative_speed=float(body.relative_speed),
            a_can_escape=bool(body.a_can_escape),
            b_can_escape=bool(body.b_can_escape),
        )
        return [contact]
    if msgtype == PLAN_FAILED:
        failed = PlanFailed(
            t_ns=t_ns, source=source, carrier=body.carrier, planner=body.planner, reason=body.reason
        )
        return [failed]
    assert msgtype == FAULT, msgtype
    fault = FaultInjected(
        t_ns=t_ns, source=source, target=body.target, kind=body.kind, detail=body.detail
    )
    if not body.has_pose:
        return [fault]
    x, y, theta = float(body.x), float(body.y), float(body.theta)
    return [fault, Pose(t_ns=t_ns, source=source, carrier=body.target, x=x, y=y, theta=theta)]


def parties(event: Event) -> tuple[str, ...]:
    """The agents an event of these topics is about (for `spice import --robots`)."""
    if isinstance(event, Contact):
        return (event.a, event.b)
    if isinstance(event, FaultInjected):
        return (event.target,)
    if isinstance(event, PlanFailed | Pose):
        return (event.carrier,)
    return ()
