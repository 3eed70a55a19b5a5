"""Events about the carriers of the fleet: membership, poses, states."""

from __future__ import annotations

from typing import ClassVar

from spice.events._base import Event

__all__ = ["CarrierJoined", "CarrierLeft", "Pose", "StateChanged"]


class CarrierJoined(Event, frozen=True, kw_only=True):
    """A carrier was switched on at a pose and asks to join the swarm (an input)."""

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


class Pose(Event, frozen=True, kw_only=True):
    """Where a carrier is: world frame of the floor map, metres and radians.

    Logged at 10 Hz per carrier, like the real robots' `map` -> base `/tf`.
    """

    topic: ClassVar[str] = "/fleet/pose"

    carrier: str
    x: float
    y: float
    theta: float


class StateChanged(Event, frozen=True, kw_only=True):
    """A state machine (carrier or workstation, named by `source`) changed state."""

    topic: ClassVar[str] = "/fleet/state_changed"

    old: str
    new: str
    reason: str = ""
