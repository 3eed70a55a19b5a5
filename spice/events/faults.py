"""Faults injected into a run from outside (inputs)."""

from __future__ import annotations

from typing import ClassVar

from spice.events._base import Event

__all__ = ["FaultInjected"]


class FaultInjected(Event, frozen=True, kw_only=True):
    """Something outside the system broke: a carrier stalled, a heartbeat was lost."""

    topic: ClassVar[str] = "/faults/injected"

    target: str
    kind: str
    detail: str = ""
