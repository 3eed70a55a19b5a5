"""The log's public record types: a channel of a file, what reading found, and what
watches a writer."""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from typing import Protocol

from spice.events import Event, EventType

__all__ = ["VIEW_SCHEMA_PREFIX", "ChannelInfo", "LogObserver", "ReadReport"]

#: The schema names of channels written for viewers, which hold no SPICE event.
VIEW_SCHEMA_PREFIX = "foxglove."


@dataclass(frozen=True, slots=True)
class ChannelInfo:
    """One channel of the file and the event type its messages decode to."""

    id: int
    topic: str
    schema_name: str
    encoding: str
    event_type: EventType | None

    @property
    def view(self) -> bool:
        """A viewer's channel (a Foxglove schema: the floor, frames, the scene), no event."""
        return self.schema_name.startswith(VIEW_SCHEMA_PREFIX)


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
    views: Counter[str] = field(default_factory=Counter)
    """Messages of viewers' channels (`ChannelInfo.view`), skipped as no event, per topic."""
    unreadable: Counter[str] = field(default_factory=Counter)
    """Messages whose payload did not decode as their type, per topic."""


class LogObserver(Protocol):
    """What sees a log's events as they are written (`LogWriter.observe`)."""

    def observe(self, event: Event) -> None:
        """One event, just before the writer appends it."""

    def finish(self) -> None:
        """The log is being closed: write what is still held back."""
