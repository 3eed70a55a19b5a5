"""Opening a rosbag2 recording, whatever state it is in.

`open_bag(path)` takes a bag folder (with `metadata.yaml`), a folder whose
`metadata.yaml` is missing, or one storage file (`.db3`, `.mcap`), and gives a
`Bag`: its topics (type, the definition the bag carries, the count its
metadata declares) and its messages as raw CDR bytes in timestamp order.

- A whole bag is read by rosbags (`rosbags.rosbag2.Reader`).
- Without `metadata.yaml` the storage files in the folder are read directly
  (rosbags reads a `.db3` or `.mcap` file on its own); the bag's notes say so
  and name the files.
- A storage file cut short (sqlite shorter than its header declares, MCAP
  without its closing magic), or one rosbags cannot open, is read by
  `spice.ros2.salvage`: every complete message is kept, and the topics'
  declared counts (from `metadata.yaml`, where there is one) say how many
  were lost.

Anything that is no bag at all raises `BagError` naming the path.
"""

from __future__ import annotations

import sqlite3
import struct
from collections.abc import Collection, Iterator
from contextlib import ExitStack
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import apsw  # rosbags' sqlite3 driver
from rosbags.interfaces import MessageDefinitionFormat
from rosbags.rosbag2 import Reader, ReaderError

from spice.ros2 import salvage
from spice.ros2.errors import BagError

__all__ = ["Bag", "Topic", "open_bag"]

_SUFFIXES = (".db3", ".mcap")
_FORMATS = {MessageDefinitionFormat.MSG: "msg", MessageDefinitionFormat.IDL: "idl"}


@dataclass(frozen=True, slots=True)
class Topic:
    """One topic of a bag, with one message type."""

    name: str
    msgtype: str
    definition_format: str = ""
    """`msg` or `idl` where the bag carries the type's definition, else empty."""
    definition: str = ""
    declared: int | None = None
    """Messages the bag's metadata (or its storage index) says the topic holds."""


@dataclass
class Bag:
    """An open recording: its topics and a way to read their messages."""

    path: Path
    storage: str
    """`sqlite3` or `mcap`."""
    files: tuple[Path, ...]
    topics: list[Topic]
    notes: list[str] = field(default_factory=list)
    """One line per thing the reader had to work around (no metadata, a cut file)."""
    salvaged: bool = False
    """Read record by record from a cut or unreadable storage file."""
    custom_data: dict[str, str] = field(default_factory=dict)
    """`custom_data` of `metadata.yaml` (a bag from `spice export` names its strategy there)."""
    _readers: list[Any] = field(default_factory=list)
    _salvage: list[tuple[int, int, bytes]] = field(default_factory=list)
    _stack: ExitStack = field(default_factory=ExitStack)

    def messages(self, wanted: Collection[int] | None = None) -> Iterator[tuple[int, int, bytes]]:
        """(topic index, timestamp ns, CDR bytes) of the wanted topics, in timestamp order."""
        if self.salvaged:
            keep = None if wanted is None else frozenset(wanted)
            for t, index, data in self._salvage:
                if keep is None or index in keep:
                    yield index, t, data
            return
        for reader, index_of in self._readers:
            connections = [
                c for c in reader.connections if wanted is None or index_of[c.id] in wanted
            ]
            if not connections:
                continue
            try:
                for connection, t, data in reader.messages(connections):
                    yield index_of[connection.id], t, _blob(data)
            except (
                ReaderError, apsw.Error, sqlite3.Error, struct.error, ValueError, OverflowError,
                MemoryError,
            ) as err:  # fmt: skip
                # Whole but damaged inside (a cut file is salvaged when it is opened).
                where = ", ".join(str(f) for f in self.files)
                raise BagError(
                    f"{where}: the storage is damaged, its messages cannot be read: {err}"
                ) from err

    def span(self) -> tuple[int, int] | None:
        """(first, last) message timestamp in ns, or None for a bag without messages."""
        if self.salvaged:
            return (self._salvage[0][0], self._salvage[-1][0]) if self._salvage else None
        spans = [(r.start_time, r.end_time - 1) for r, _ in self._readers if r.message_count]
        if not spans:
            return None
        return min(a for a, _ in spans), max(b for _, b in spans)

    def message_count(self) -> int:
        """Messages the storage holds (readable ones, for a salvaged bag)."""
        if self.salvaged:
            return len(self._salvage)
        return sum(r.message_count for r, _ in self._readers)

    def recorded_custom(self) -> dict[str, Any] | None:
        """The `custom_data` rosbags read from `metadata.yaml`, if it opened the bag."""
        if not self._readers:
            return None
        # rosbags' Reader keeps what it read in its version's reader (`storage`).
        metadata = getattr(getattr(self._readers[0][0], "storage", None), "metadata", None)
        custom: dict[str, Any] | None = getattr(metadata, "custom", None)
        return custom

    def close(self) -> None:
        """Close the storage files."""
        self._stack.close()

    def __enter__(self) -> Bag:
        return self

    def __exit__(self, *_: object) -> None:
        self.close()


def _blob(data: object) -> bytes:
    """A message's data as bytes; a damaged database may hold text or a number in the data
    column, kept so (the importer counts it as undecodable, never drops it)."""
    if isinstance(data, bytes):
        return data
    if isinstance(data, bytearray | memoryview):
        return bytes(data)
    if isinstance(data, str):
        return data.encode("utf-8", "surrogateescape")
    return b"" if data is None else str(data).encode()


def open_bag(path: str | Path) -> Bag:
    """Open the recording at `path` (a bag folder or one storage file); BagError if none."""
    path = Path(path)
    if not path.exists():
        raise BagError(f"{path}: no such file or folder")
    if path.is_file():
        if path.suffix not in _SUFFIXES:
            raise BagError(
                f"{path}: not a rosbag2 storage file; expected a bag folder or a .db3 or .mcap file"
            )
        return _open_files(path, [path], declared={}, notes=[])
    files = sorted(p for p in path.iterdir() if p.suffix in _SUFFIXES and p.is_file())
    meta = path / "metadata.yaml"
    if not meta.exists():
        if not files:
            raise BagError(
                f"{path}: not a rosbag2 bag: no metadata.yaml and no .db3 or .mcap storage "
                "file in the folder"
            )
        names = ", ".join(p.name for p in files)
        note = f"{path} has no metadata.yaml; reading its storage file {names} directly"
        return _open_files(path, files, declared={}, notes=[note])
    if files and not any(_is_cut(p) for p in files):
        # The usual bag: rosbags reads metadata.yaml itself (YAML parsing is slow enough
        # to show in an import), so it is parsed here only when rosbags cannot open it.
        try:
            bag = _rosbags(path, [path], {})
        except Exception:
            pass
        else:
            bag.custom_data = {str(k): str(v) for k, v in (bag.recorded_custom() or {}).items()}
            return bag
    declared, listed, custom, why = _metadata(meta)
    if why:
        if not files:
            raise BagError(f"{meta}: {why}, and the folder holds no .db3 or .mcap file")
        names = ", ".join(p.name for p in files)
        return _open_files(path, files, declared={}, notes=[f"{meta}: {why}; reading {names}"])
    missing = [name for name in listed if not (path / name).exists()]
    if missing:
        raise BagError(f"{path}: metadata.yaml lists storage files that are missing: {missing}")
    stored = [path / name for name in listed]
    if any(_is_cut(p) for p in stored):
        bag = _open_files(path, stored, declared=declared, notes=[])
    else:
        try:
            bag = _rosbags(path, [path], declared)
        except Exception as err:  # rosbags' ReaderError and whatever its storage raises
            note = f"rosbags cannot read {path} ({err}); reading its storage files record by record"
            bag = _salvaged(path, stored, declared, [note])
    bag.custom_data = custom
    return bag


def _metadata(
    meta: Path,
) -> tuple[dict[tuple[str, str], int], list[str], dict[str, str], str]:
    """Declared counts by (topic, type), the storage files, custom data, or why it is unusable."""
    from ruamel.yaml import YAML  # rosbags' own YAML library

    try:
        info = YAML(typ="safe").load(meta.read_text())["rosbag2_bagfile_information"]
        declared = {
            (t["topic_metadata"]["name"], t["topic_metadata"]["type"]): int(t["message_count"])
            for t in info["topics_with_message_count"]
        }
        listed = [Path(str(p)).name for p in info["relative_file_paths"]]
        custom = {str(k): str(v) for k, v in (info.get("custom_data") or {}).items()}
    except Exception as err:  # YAML errors, missing keys, wrong types
        return {}, [], {}, f"not a rosbag2 metadata file ({type(err).__name__}: {err})"
    return declared, listed, custom, ""


def _is_cut(path: Path) -> bool:
    return salvage.mcap_is_cut(path) if path.suffix == ".mcap" else salvage.sqlite_is_cut(path)


def _open_files(
    path: Path, files: list[Path], declared: dict[tuple[str, str], int], notes: list[str]
) -> Bag:
    """A bag read from its storage files (no usable metadata, or a cut file)."""
    if any(_is_cut(p) for p in files):
        return _salvaged(path, files, declared, notes)
    try:
        return _rosbags(path, files, declared, notes)
    except Exception as err:  # a storage file rosbags cannot open
        notes = [*notes, f"rosbags cannot read {files[0]} ({err}); reading it record by record"]
        return _salvaged(path, files, declared, notes)


def _rosbags(
    path: Path,
    sources: list[Path],
    declared: dict[tuple[str, str], int],
    notes: list[str] | None = None,
) -> Bag:
    bag = Bag(path, "", tuple(sources), [], list(notes or []))
    topics: dict[tuple[str, str], int] = {}
    try:
        for source in sources:
            reader = bag._stack.enter_context(Reader(source))
            index_of: dict[int, int] = {}
            for c in reader.connections:
                key = (c.topic, c.msgtype)
                if key not in topics:
                    topics[key] = len(bag.topics)
                    fmt = _FORMATS.get(c.msgdef.format, "")
                    count = declared.get(key, c.msgcount)
                    if not isinstance(count, int):  # a damaged database's column
                        count = None
                    bag.topics.append(
                        Topic(c.topic, c.msgtype, fmt, c.msgdef.data if fmt else "", count)
                    )
                index_of[c.id] = topics[key]
            bag._readers.append((reader, index_of))
    except BaseException:
        bag.close()
        raise
    files = sorted(path.glob("*.mcap")) if path.is_dir() else sources
    bag.storage = "mcap" if any(p.suffix == ".mcap" for p in files) else "sqlite3"
    return bag


def _salvaged(
    path: Path, files: list[Path], declared: dict[tuple[str, str], int], notes: list[str]
) -> Bag:
    storage = "mcap" if files[0].suffix == ".mcap" else "sqlite3"
    bag = Bag(path, storage, tuple(files), [], list(notes), salvaged=True)
    topics: dict[tuple[str, str], int] = {}
    rows: list[tuple[int, int, bytes]] = []
    for file in files:
        part = (
            salvage.salvage_mcap(file) if file.suffix == ".mcap" else salvage.salvage_sqlite(file)
        )
        index_of: dict[int, int] = {}
        for key_id, key in sorted(part.topics.items()):
            if key not in topics:
                topics[key] = len(bag.topics)
                fmt, text = part.definitions.get(key[1], ("", ""))
                bag.topics.append(Topic(key[0], key[1], fmt, text, declared.get(key)))
            index_of[key_id] = topics[key]
        rows.extend((t, index_of[k], data) for t, k, data in part.messages if k in index_of)
        cut = sum(part.cut.values())
        lost = f"; {cut} messages cut mid-way" if cut else ""
        if part.unreadable:
            lost += (
                f"; {len(part.unreadable)} chunks unreadable, their messages lost "
                f"(first: {part.unreadable[0]})"
            )
        bag.notes.append(f"{file.name} is cut short: {part.why}{lost}")
    if not bag.topics:
        raise BagError(
            f"{path}: nothing readable: {'; '.join(bag.notes)}" if bag.notes else f"{path}: empty"
        )
    rows.sort(key=lambda r: r[0])
    bag._salvage = rows
    return bag
