"""Events that frame a run: its header and its end."""

from __future__ import annotations

from typing import ClassVar

import msgspec

from spice.events._base import Event, NonNegInt

__all__ = ["RunEnded", "RunStarted", "Version"]


class Version(msgspec.Struct, frozen=True, kw_only=True, gc=False):
    """The version of one piece of software a run was made with."""

    name: str
    version: str


class RunStarted(Event, frozen=True, kw_only=True):
    """The run header: everything needed to reproduce the run.

    `config` is the resolved scenario as canonical JSON (sorted keys, no
    whitespace), so two runs with the same configuration carry the same bytes.
    """

    topic: ClassVar[str] = "/run/started"

    run_id: str
    scenario: str
    floor: str
    strategy: str
    queues: str
    allocator: str
    carriers: NonNegInt
    seed: NonNegInt
    duration_ns: NonNegInt
    config: str
    versions: tuple[Version, ...] = ()


class RunEnded(Event, frozen=True, kw_only=True):
    """The last event of a run that ended in an orderly way."""

    topic: ClassVar[str] = "/run/ended"

    reason: str
    """`completed` (the duration ran out), `stopped` (by the user) or `failed`."""
    detail: str = ""
