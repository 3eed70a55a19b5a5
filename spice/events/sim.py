"""Events of the simulator about the physical world."""

from __future__ import annotations

from typing import ClassVar

from spice.events._base import Event

__all__ = ["Contact"]


class Contact(Event, frozen=True, kw_only=True):
    """Two bodies touched: two carriers, or a carrier (`a`) and a wall or workstation (`b`)."""

    topic: ClassVar[str] = "/sim/contact"

    a: str
    b: str
    relative_speed: float
    """Closing speed at the moment of contact, m/s."""
    a_can_escape: bool
    b_can_escape: bool
