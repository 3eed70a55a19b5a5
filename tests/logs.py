"""Copies of recorded runs with one event changed: what replay tests feed it."""

from __future__ import annotations

from pathlib import Path

import msgspec

from spice.log import LogReader, LogWriter


def copy_with(run: Path, out: Path, index: int, change: dict[str, object]) -> None:
    """A copy of the log with one event's fields changed, its metadata kept."""
    with LogReader(run) as log:
        events = list(log.events())
        metadata = log.metadata()
    events[index] = msgspec.structs.replace(events[index], **change)
    with LogWriter(out, metadata=metadata["spice.run"], flush_wall_s=None) as w:
        w.write_all(events)
