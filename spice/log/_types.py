"""The reader's public record types: a channel of a file, and what reading found."""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

from spice.events import EventType

__all__ = ["ChannelInfo", "ReadReport"]


@dataclass(frozen=True, slots=True)
class ChannelInfo:
    """One channel of the file and the event type its messages decode to."""

    id: int
    topic: str
    schema_name: str
    encoding: str
    event_type: EventType | None


@dataclass
class ReadReport:
    """What the reader found out about the file while reading it."""

    path: Path
    file_size: int
    clean: bool = False
    """The file has a valid footer and summary (it was closed by its writer) and every
    chunk read so far could be read."""
    end_offset: int = 0
    """Bytes of the file that were read as complete records."""
    end_reason: str = ""
    """Why reading stopped before the end of the file, or ''."""
    corrupt_at: int | None = None
    """The byte offset of a chunk that could not be read, where reading stopped."""
    unknown: Counter[str] = field(default_factory=Counter)
    """Messages skipped because their topic has no event type here, per topic."""
    unreadable: Counter[str] = field(default_factory=Counter)
    """Messages whose payload did not decode as their type, per topic."""
