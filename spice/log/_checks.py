"""What the writer checks and derives apart from writing: finite numbers, the clock
origin, and the summary section's bytes."""

from __future__ import annotations

import math
import zlib
from collections.abc import Mapping
from pathlib import Path

import msgspec
from mcap.records import Footer, Statistics, SummaryOffset

from spice.errors import LogError
from spice.events import Event
from spice.log._records import MAGIC, Opcode, encode_record
from spice.log.metadata import RunMetadata

__all__ = ["clock_origin", "reject_non_finite", "statistics", "summary_and_footer"]


def summary_and_footer(summary_start: int, groups: list[tuple[Opcode, bytes]]) -> bytes:
    """The summary (its non-empty groups of records), the summary offsets, the footer with
    its CRC and the closing magic, for a summary starting at byte `summary_start`."""
    summary = bytearray()
    offsets = bytearray()
    for opcode, data in groups:
        if data:
            start = summary_start + len(summary)
            offsets += encode_record(SummaryOffset(opcode, start, len(data)))
            summary += data
    summary_offset_start = summary_start + len(summary)
    footer = encode_record(Footer(summary_start, summary_offset_start, 0))
    crc = zlib.crc32(footer[:-4], zlib.crc32(offsets, zlib.crc32(summary)))
    footer = encode_record(Footer(summary_start, summary_offset_start, crc))
    return bytes(summary) + bytes(offsets) + footer + MAGIC


def statistics(
    counts: list[int], schemas: int, metadata: int, chunks: int, first: int, last: int
) -> Statistics:
    """The summary's Statistics record: `counts` is the messages per channel id."""
    return Statistics(
        message_count=sum(counts),
        schema_count=schemas,
        channel_count=len(counts),
        attachment_count=0,
        metadata_count=metadata,
        chunk_count=chunks,
        message_start_time=first,
        message_end_time=last,
        channel_message_counts={i: n for i, n in enumerate(counts) if n},
    )


def clock_origin(path: Path, metadata: RunMetadata | Mapping[str, str] | None) -> int:
    """The clock origin a log's metadata names (`RunMetadata.clock_origin_ns`), or 0."""
    if isinstance(metadata, RunMetadata):
        return metadata.clock_origin_ns or 0
    if metadata is None or "clock_origin_ns" not in metadata:
        return 0
    return RunMetadata.decode(metadata, path).clock_origin_ns or 0


def reject_non_finite(path: Path, event: Event) -> None:
    """LogError naming the first field of `event` that is NaN or infinite (JSON has none)."""
    bad = _first_non_finite(event, type(event).__name__)
    if bad is not None:
        raise LogError(f"{path}: {bad[0]}={bad[1]} is not a finite number; JSON cannot hold it")


def _first_non_finite(value: object, where: str) -> tuple[str, float] | None:
    if isinstance(value, float):
        return None if math.isfinite(value) else (where, value)
    if isinstance(value, msgspec.Struct):
        for field in msgspec.structs.fields(value):
            found = _first_non_finite(getattr(value, field.name), f"{where}.{field.name}")
            if found:
                return found
    elif isinstance(value, tuple | list):
        for i, item in enumerate(value):
            found = _first_non_finite(item, f"{where}[{i}]")
            if found:
                return found
    return None
