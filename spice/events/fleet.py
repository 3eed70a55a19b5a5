"""Events about the agents of the swarm: membership, liveness, poses, states."""

from __future__ import annotations

from typing import ClassVar

from spice.events._base import Event

__all__ = [
    "AgentLost",
    "CarrierJoined",
    "CarrierLeft",
    "Heartbeat",
    "Pose",
    "Registered",
    "RegistrationRejected",
    "RegistrationRequested",
    "StateChanged",
]


class CarrierJoined(Event, frozen=True, kw_only=True):
    """A carrier was switched on at a pose (an input: the operator started it)."""

    topic: ClassVar[str] = "/fleet/carrier_joined"

    carrier: str
    x: float
    y: float
    theta: float


class CarrierLeft(Event, frozen=True, kw_only=True):
    """A carrier was switched off or lost (an input)."""

    topic: ClassVar[str] = "/fleet/carrier_left"

    carrier: str
    reason: str = ""


class RegistrationRequested(Event, frozen=True, kw_only=True):
    """An agent (named by `source`) asks the swarm manager to register it."""

    topic: ClassVar[str] = "/fleet/registration_requested"

    agent: str
    kind: str


class Registered(Event, frozen=True, kw_only=True):
    """The swarm manager accepted an agent (carrier or workstation) under its id."""

    topic: ClassVar[str] = "/fleet/registered"

    agent: str
    kind: str
    """`carrier` or the workstation type (`lid`, `fuses`, `drill`, `back_cover`)."""


class RegistrationRejected(Event, frozen=True, kw_only=True):
    """The swarm manager refused a registration, for example of an id already in use."""

    topic: ClassVar[str] = "/fleet/registration_rejected"

    agent: str
    kind: str
    reason: str


class Heartbeat(Event, frozen=True, kw_only=True):
    """An agent (named by `source`) says it is alive; sent once per second."""

    topic: ClassVar[str] = "/fleet/heartbeat"


class AgentLost(Event, frozen=True, kw_only=True):
    """An agent's heartbeat stopped for longer than the timeout: it is now unknown."""

    topic: ClassVar[str] = "/fleet/agent_lost"

    agent: str
    silent_ns: int


class Pose(Event, frozen=True, kw_only=True):
    """Where a carrier is: world frame of the floor map, metres, radians, m/s, rad/s.

    In a simulated run this is the simulator's ground truth, logged at 10 Hz
    per carrier like the real robots' `map` -> base `/tf`; `v` and `omega` are
    the body velocities the carrier moved with (0 where unknown, as in a
    recording).
    """

    topic: ClassVar[str] = "/fleet/pose"

    carrier: str
    x: float
    y: float
    theta: float
    v: float = 0.0
    omega: float = 0.0


class StateChanged(Event, frozen=True, kw_only=True):
    """A state machine (carrier or workstation, named by `source`) changed state."""

    topic: ClassVar[str] = "/fleet/state_changed"

    old: str
    new: str
    reason: str = ""
