"""Reading what is left of a cut rosbag2 storage file, record by record.

rosbags opens neither a `.db3` file cut short (sqlite reports the image as
malformed) nor an MCAP file without its footer. Both formats are sequences
of self-describing pieces, so the complete ones can still be read:

- **sqlite3**: every page of the file is looked at on its own; table leaf
  pages hold the rows. A `messages` row is (NULL id alias, topic id,
  timestamp, blob), a `topics` row starts with a NULL id and a `/topic` name,
  a `message_definitions` row names its encoding (`ros2msg`, `ros2idl`).
  A message whose overflow pages lie beyond the cut is counted as cut, not kept.
- **MCAP**: records are read from the start until the first incomplete one,
  on the log package's record layer (`spice.log.salvage_records`, the only
  place that parses MCAP bytes); a chunk cut short gives the messages of the
  part that decompresses, a chunk whose data does not decompress is listed.

Both return every complete message in timestamp order (ties by file order).
"""

from __future__ import annotations

import struct
from dataclasses import dataclass, field
from pathlib import Path

from spice.log import SalvagedMessage, mcap_is_cut, salvage_records

__all__ = ["Salvage", "mcap_is_cut", "salvage_mcap", "salvage_sqlite", "sqlite_is_cut"]

_SQLITE_MAGIC = b"SQLite format 3\x00"
_TABLE_LEAF = 0x0D


@dataclass
class Salvage:
    """The readable part of a cut storage file."""

    topics: dict[int, tuple[str, str]] = field(default_factory=dict)
    """Storage topic id -> (topic, msgtype)."""
    definitions: dict[str, tuple[str, str]] = field(default_factory=dict)
    """msgtype -> (format `msg` or `idl`, text), where the file carries them."""
    messages: list[tuple[int, int, bytes]] = field(default_factory=list)
    """(timestamp, storage topic id, data), in timestamp order."""
    cut: dict[int, int] = field(default_factory=dict)
    """Storage topic id -> messages seen whose data was cut off."""
    why: str = ""
    """Where and why reading stopped."""
    unreadable: list[str] = field(default_factory=list)
    """One line per MCAP chunk whose data could not be read: its messages are lost."""


def sqlite_is_cut(path: Path) -> bool:
    """Whether a sqlite file is shorter than the page count its header declares."""
    with open(path, "rb") as f:
        header = f.read(100)
        f.seek(0, 2)
        size = f.tell()
    if len(header) < 100 or not header.startswith(_SQLITE_MAGIC):
        return True
    page_size = _page_size(header)
    (pages,) = struct.unpack_from(">I", header, 28)
    (changes,) = struct.unpack_from(">I", header, 24)
    (valid_for,) = struct.unpack_from(">I", header, 92)
    declared = pages * page_size if pages and changes == valid_for else 0
    return size % page_size != 0 or size < declared


def salvage_mcap(path: Path) -> Salvage:
    """The complete messages of an MCAP file, up to the first incomplete record.

    The records come from `spice.log.salvage_records`: a chunk cut short is
    decompressed as far as its bytes go (zstd and lz4 decompress a prefix),
    so the messages it holds before the cut are kept.
    """
    out = Salvage()
    found: list[tuple[int, int, int, bytes]] = []
    records = salvage_records(path)
    for record in records:
        if isinstance(record, SalvagedMessage):
            found.append((record.log_time, len(found), record.channel, record.data))
            continue
        out.topics[record.id] = (record.topic, record.schema_name)
        if record.schema_encoding in ("ros2msg", "ros2idl"):
            text = record.schema_data.decode("utf-8", "replace")
            out.definitions[record.schema_name] = (record.schema_encoding[4:], text)
    out.why, out.unreadable = records.why, records.unreadable
    found.sort()
    out.messages = [(t, channel, blob) for t, _, channel, blob in found]
    return out


def salvage_sqlite(path: Path) -> Salvage:
    """The rows of every complete table leaf page of a rosbag2 `.db3` file."""
    data = path.read_bytes()
    out = Salvage()
    if not data.startswith(_SQLITE_MAGIC) or len(data) < 100:
        out.why = "the file does not start with a whole sqlite header"
        return out
    page_size = _page_size(data)
    usable = page_size - data[20]
    found: list[tuple[int, int, int, bytes]] = []
    skipped = 0
    for number in range(1, len(data) // page_size + 1):
        start = (number - 1) * page_size
        at = start + (100 if number == 1 else 0)
        if data[at] != _TABLE_LEAF:
            continue
        (cells,) = struct.unpack_from(">H", data, at + 3)
        for i in range(min(cells, (page_size - (at - start) - 8) // 2)):
            try:
                (pointer,) = struct.unpack_from(">H", data, at + 8 + 2 * i)
                rowid, payload = _cell(data, start + pointer, usable, page_size)
                _row(out, found, rowid, payload)
            except (IndexError, struct.error, ValueError):
                skipped += 1  # a cell cut mid-way, damaged, or not a row: counted, not kept
    pages = len(data) // page_size
    out.why = (
        f"read {pages} complete pages of {page_size} bytes ({len(data) % page_size} left over)"
    )
    if skipped:
        out.why += f"; {skipped} cells that are no complete row skipped"
    found.sort()
    out.messages = [(t, topic, blob) for t, _, topic, blob in found]
    return out


def _page_size(header: bytes) -> int:
    (size,) = struct.unpack_from(">H", header, 16)
    return 65536 if size == 1 else size


def _varint(data: bytes, at: int) -> tuple[int, int]:
    value = 0
    for i in range(8):
        byte = data[at + i]
        value = (value << 7) | (byte & 0x7F)
        if byte < 0x80:
            return value, at + i + 1
    return (value << 8) | data[at + 8], at + 9


class _Cut(ValueError):
    """A payload continues on a page beyond the end of the file."""

    def __init__(self, rowid: int, local: bytes) -> None:
        super().__init__("payload cut")
        self.rowid, self.local = rowid, local


def _cell(data: bytes, at: int, usable: int, page_size: int) -> tuple[int, bytes | _Cut]:
    """(rowid, payload) of a table leaf cell, following its overflow pages."""
    size, at = _varint(data, at)
    rowid, at = _varint(data, at)
    most = usable - 35
    if size <= most:
        return rowid, data[at : at + size]
    least = (usable - 12) * 32 // 255 - 23
    local = least + (size - least) % (usable - 4)
    if local > most:
        local = least
    parts = [data[at : at + local]]
    (page,) = struct.unpack_from(">I", data, at + local)
    left = size - local
    while left > 0:
        start = (page - 1) * page_size
        if page == 0 or start + page_size > len(data):
            return rowid, _Cut(rowid, b"".join(parts))
        (page,) = struct.unpack_from(">I", data, start)
        take = min(left, usable - 4)
        parts.append(data[start + 4 : start + 4 + take])
        left -= take
    return rowid, b"".join(parts)


def _row(
    out: Salvage, found: list[tuple[int, int, int, bytes]], rowid: int, payload: bytes | _Cut
) -> None:
    """File a row by its shape: a message, a topic, a message definition, or nothing."""
    cut = isinstance(payload, _Cut)
    values = _record(payload.local if isinstance(payload, _Cut) else payload, partial=cut)
    head = values[:3]
    if len(head) == 3 and head[0] is None and isinstance(head[1], int) and isinstance(head[2], int):
        topic, stamp = head[1], head[2]
        blob = values[3] if len(values) == 4 else None
        if cut or not isinstance(blob, bytes):
            out.cut[topic] = out.cut.get(topic, 0) + 1
        else:
            found.append((stamp, rowid, topic, blob))
        return
    if cut or not values or values[0] is not None:
        return
    texts = [v for v in values[1:] if isinstance(v, str)]
    if len(texts) != len(values) - 1:
        return
    if len(texts) >= 4 and texts[0].startswith("/"):
        out.topics[rowid] = (texts[0], texts[1])
    elif len(texts) >= 3 and texts[1] in ("ros2msg", "ros2idl") and texts[2]:
        out.definitions[texts[0]] = (texts[1][4:], texts[2])


def _record(payload: bytes, *, partial: bool = False) -> list[int | float | str | bytes | None]:
    """The values of a sqlite record; with `partial`, as many as the bytes hold."""
    header_size, at = _varint(payload, 0)
    types = []
    while at < header_size:
        kind, at = _varint(payload, at)
        types.append(kind)
    values: list[int | float | str | bytes | None] = []
    at = header_size
    for kind in types:
        if kind == 0:
            values.append(None)
            continue
        if kind in (8, 9):
            values.append(kind - 8)
            continue
        width = _WIDTHS.get(kind) or ((kind - 12) // 2 if kind >= 12 else 0)
        if at + width > len(payload):
            if partial:
                break
            raise ValueError("record shorter than its header says")
        raw = payload[at : at + width]
        at += width
        if kind == 7:
            values.append(struct.unpack(">d", raw)[0])
        elif kind < 7:
            values.append(int.from_bytes(raw, "big", signed=True))
        elif kind % 2 == 0:
            values.append(bytes(raw))
        else:
            values.append(raw.decode("utf-8", "replace"))
    return values


_WIDTHS = {1: 1, 2: 2, 3: 3, 4: 4, 5: 6, 6: 8, 7: 8}
