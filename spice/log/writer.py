"""The append-only MCAP writer.

One channel per topic, JSON message encoding with `jsonschema` schemas derived
from the event types, zstd chunks each followed by its message indexes, and a
summary (schemas, channels, statistics, metadata and chunk indexes, summary
offsets) at the end, so Foxglove and any MCAP tool can open the file.

Log times are run time plus the run's clock origin (`RunMetadata.clock_origin_ns`,
its wall-clock start; 0 when the metadata names none), so a viewer's timeline
is real; `LogReader` gives run time back. Channels that hold no event (a
viewer's scene, `spice.scene`) are made with `add_channel`, and an observer
(`observe`) sees each event just before it is written.

Durability: a chunk is finished and handed to the OS when its events span 1 s
of run time, when it reaches `chunk_bytes`, or when it has been open for
`flush_wall_s` of wall time, whichever comes first. A process killed at any
moment leaves a file whose finished chunks all read back, so it loses at most
that window. The wall-time rule makes chunk boundaries depend on the machine's
speed; pass `flush_wall_s=None` when byte-identical files matter more than
durability in wall time (a simulation in virtual time, where 1 s of run time
passes in milliseconds anyway). The `add_channel` channels' chunks may span
longer (`side_run_ns`): their transforms compress better with more of their
own past beside them.
"""

from __future__ import annotations

import os
import time
from collections import deque
from collections.abc import Callable, Iterable, Mapping
from concurrent.futures import Future, ThreadPoolExecutor
from pathlib import Path
from struct import error as struct_error
from types import TracebackType
from typing import IO

import msgspec
import zstandard
from mcap.records import (
    Channel,
    ChunkIndex,
    DataEnd,
    Header,
    Metadata,
    MetadataIndex,
    Schema,
)

from spice import __version__
from spice.errors import LogError
from spice.events import Event, EventType, schema_bytes
from spice.log._checks import clock_origin, reject_non_finite, statistics, summary_and_footer
from spice.log._pending import Packed, Pending, chunk_record, pack_chunk
from spice.log._records import MAGIC, MESSAGE_HEADER, Opcode, encode_record
from spice.log._types import LogObserver
from spice.log.metadata import RUN, RunMetadata

__all__ = ["PROFILE", "LogObserver", "LogWriter"]

PROFILE = "spice"
RUN_METADATA = RUN
_SECOND = 1_000_000_000
#: Chunks compressing in the background before the writer waits for the oldest.
_IN_FLIGHT = 4


class LogWriter:
    """Write typed events to a new MCAP file, in log-time order.

    Use as a context manager; `close()` writes the summary. A writer that is
    never closed leaves a readable file without summary (see `LogReader`).
    """

    def __init__(
        self,
        path: str | os.PathLike[str],
        *,
        metadata: RunMetadata | Mapping[str, str] | None = None,
        overwrite: bool = False,
        chunk_bytes: int = 1 << 20,
        flush_run_ns: int = _SECOND,
        side_run_ns: int | None = None,
        flush_wall_s: float | None = 0.1,
        compression: str = "zstd",
        fsync: bool = False,
        wall_clock: Callable[[], float] = time.monotonic,
    ) -> None:
        if compression not in ("zstd", ""):
            raise LogError(f"compression {compression!r} is not supported; use 'zstd' or ''")
        self.path = Path(path)
        try:
            self._file: IO[bytes] = open(self.path, "wb" if overwrite else "xb")  # noqa: SIM115
        except FileExistsError:
            raise LogError(
                f"{self.path}: file exists; choose another name, or replace it (--force)"
            ) from None
        except OSError as err:
            raise LogError(f"{self.path}: cannot create the log: {err.strerror}") from err
        self._flush_wall_s = flush_wall_s
        self._compression = compression
        self._compress = zstandard.ZstdCompressor(level=3).compress if compression else bytes
        # The scene's chunks are mostly transforms, numbers in one fixed frame: level 7 finds
        # a quarter more of their repeats than 3 does, for 5 ms per minute of a run.
        self._compress_side = zstandard.ZstdCompressor(level=9).compress if compression else bytes
        self._fsync = fsync
        self._wall = wall_clock
        self._encode = msgspec.json.Encoder().encode
        self._offset = 0
        self._closed = False
        self._schemas: list[Schema] = []
        self._channels: list[Channel] = []
        self._channel_of: dict[EventType, int] = {}
        self._own_channels: set[int] = set()
        self._events = 0
        self._sequence: list[int] = []
        self._counts: list[int] = []
        self._chunk_indexes: list[ChunkIndex] = []
        self._metadata_indexes: list[MetadataIndex] = []
        self._first_t: int | None = None
        self._last_t = 0
        # In virtual time (no wall-clock flushes) a chunk compresses while the next fills.
        self._worker = (
            ThreadPoolExecutor(1, thread_name_prefix="spice-log")
            if flush_wall_s is None and compression
            else None
        )
        self._inflight: deque[tuple[Packed, Future[bytes]]] = deque()
        self._chunk = Pending(flush_run_ns, chunk_bytes)
        """The open chunk of events."""
        self._side = Pending(flush_run_ns if side_run_ns is None else side_run_ns, chunk_bytes)
        """The open chunk of the `add_channel` channels."""
        self._origin = clock_origin(self.path, metadata)
        self._observer: LogObserver | None = None
        self._seen: list[Event] = []
        self._batch = 1
        self._side_t = 0
        header = Header(profile=PROFILE, library=f"spice {__version__}")
        self._emit(MAGIC + encode_record(header))
        if metadata is not None:
            record = metadata.encode() if isinstance(metadata, RunMetadata) else metadata
            self.add_metadata(RUN_METADATA, record)

    # -- public API -------------------------------------------------------

    def write(self, event: Event) -> None:
        """Append one event; its `t_ns` must not be earlier than the last one's."""
        cls = type(event)
        channel = self._channel_of.get(cls)
        if channel is None:
            channel = self._add_channel(cls)
        t = event.t_ns
        if not isinstance(t, int) or not 0 <= t < 1 << 63:
            raise LogError(
                f"{self.path}: {cls.__name__}.t_ns={t!r} is not a run time in ns (0..2**63)"
            )
        if self._observer is not None:
            seen = self._seen
            seen.append(event)
            if len(seen) >= self._batch:
                self._feed()
        t += self._origin
        if t < self._last_t:
            raise LogError(
                f"{self.path}: event {cls.__name__} at t_ns={t - self._origin} is earlier than "
                f"the last event at t_ns={self._last_t - self._origin}; the log is written in "
                "log-time order"
            )
        data = self._encode_checked(event)
        self._append(channel, t, data, self._chunk)
        self._last_t = t
        self._events += 1

    def write_message(self, channel: int, t_ns: int, data: bytes) -> None:
        """Append a message of an `add_channel` channel at run time `t_ns` (not observed)."""
        if channel not in self._own_channels:
            raise LogError(f"{self.path}: channel {channel} was not made by add_channel")
        t = t_ns + self._origin
        if t < self._side_t:
            raise LogError(
                f"{self.path}: a message on {self._channels[channel].topic} at t_ns={t_ns} is "
                f"earlier than the last one at t_ns={self._side_t - self._origin}"
            )
        self._append(channel, t, data, self._side)
        self._side_t = t

    def add_channel(self, topic: str, schema_name: str, schema: bytes) -> int:
        """A channel of JSON messages that are no SPICE event (a viewer's scene, say), with
        their JSON Schema; returns its id for `write_message`."""
        channel = self._new_channel(topic, schema_name, schema, self._side)
        self._own_channels.add(channel)
        return channel

    def observe(self, observer: LogObserver | None, batch: int = 1) -> None:
        """Let `observer` see the events written (None: stop): each as it is written with
        `batch` 1, else `batch` at a time, and the rest at `flush` and `close`."""
        self._observer = observer
        self._batch = batch

    def _feed(self) -> None:
        seen, self._seen = self._seen, []
        if self._observer is not None and seen:
            # An observer may take a batch in one call (`ScenePainter.observe_all`).
            observe_all = getattr(self._observer, "observe_all", None)
            if observe_all is not None:
                observe_all(seen)
                return
            observe = self._observer.observe
            for event in seen:
                observe(event)

    @property
    def clock_origin_ns(self) -> int:
        """Unix time of run time 0, ns: log times are run time plus it (0: none)."""
        return self._origin

    def _append(self, channel: int, t: int, data: bytes, pending: Pending) -> None:
        if pending.times and (
            t - pending.times[0] >= pending.span_ns or pending.size >= pending.max_bytes
        ):
            self._finish_chunk(pending)
        if not pending.times:
            pending.opened = self._wall()
        pending.channels.append(channel)
        pending.times.append(t)
        pending.data.append(data)
        pending.size += len(data) + MESSAGE_HEADER.size
        if self._flush_wall_s is not None and self._wall() - pending.opened >= self._flush_wall_s:
            self._finish_chunk(pending)

    def write_all(self, events: Iterable[Event]) -> None:
        """Append events in order."""
        for event in events:
            self.write(event)

    def poll(self) -> None:
        """Finish an open chunk that has waited `flush_wall_s`; call it when idle."""
        if self._flush_wall_s is None:
            return
        for pending in (self._chunk, self._side):
            if pending.times and self._wall() - pending.opened >= self._flush_wall_s:
                self._finish_chunk(pending)

    def flush(self) -> None:
        """Finish the open chunks now and hand everything written to the OS."""
        self._feed()
        self._finish_chunk(self._chunk)
        self._finish_chunk(self._side)
        self._drain()

    def add_metadata(self, name: str, values: Mapping[str, str]) -> None:
        """Write a metadata record (string to string) outside the chunks."""
        self._drain()
        try:
            record = encode_record(Metadata(name=name, metadata=dict(values)))
        except (TypeError, AttributeError, struct_error) as err:
            raise LogError(f"{self.path}: metadata {name!r} must map strings to strings") from err
        self._metadata_indexes.append(
            MetadataIndex(offset=self._offset, length=len(record), name=name)
        )
        self._emit(record)

    def close(self) -> None:
        """Let the observer finish, finish the last chunks and write the summary and footer."""
        if self._closed:
            return
        if self._observer is not None:
            self._feed()
            observer, self._observer = self._observer, None
            observer.finish()
        self._finish_chunk(self._chunk)
        self._finish_chunk(self._side)
        self._drain()
        if self._worker is not None:
            self._worker.shutdown()
        self._closed = True
        # No data-section CRC (0: "not available", the mcap library's default):
        # it would cover the wall-clock metadata, so two runs of one config
        # would differ beyond those fields; every chunk carries its own CRC.
        self._emit(encode_record(DataEnd(data_section_crc=0)))
        stats = statistics(
            self._counts, len(self._schemas), len(self._metadata_indexes),
            len(self._chunk_indexes), self._first_t or 0, max(self._last_t, self._side_t),
        )  # fmt: skip
        groups: list[tuple[Opcode, bytes]] = [
            (Opcode.SCHEMA, b"".join(encode_record(s) for s in self._schemas)),
            (Opcode.CHANNEL, b"".join(encode_record(c) for c in self._channels)),
            (Opcode.STATISTICS, encode_record(stats)),
            (Opcode.METADATA_INDEX, b"".join(encode_record(m) for m in self._metadata_indexes)),
            (Opcode.CHUNK_INDEX, b"".join(encode_record(c) for c in self._chunk_indexes)),
        ]
        self._file.write(summary_and_footer(self._offset, groups))
        self._file.flush()
        if self._fsync:
            os.fsync(self._file.fileno())
        self._file.close()

    @property
    def message_count(self) -> int:
        """Messages written so far (events and those of `add_channel`'s channels)."""
        return sum(self._counts) + len(self._chunk.times) + len(self._side.times)

    @property
    def event_count(self) -> int:
        """Events written so far (`write`), in finished chunks or pending."""
        return self._events

    def __enter__(self) -> LogWriter:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()

    # -- internals --------------------------------------------------------

    def _emit(self, data: bytes) -> None:
        self._file.write(data)
        self._offset += len(data)

    def _encode_checked(self, event: Event) -> bytes:
        try:
            data = self._encode(event)
        except (TypeError, ValueError, OverflowError) as err:
            raise LogError(f"{self.path}: cannot encode {type(event).__name__}: {err}") from err
        if b"null" in data:
            # JSON has no NaN or infinity: msgspec writes them as null, which
            # would make the event unreadable. Check the rare case exactly.
            reject_non_finite(self.path, event)
        return data

    def _add_channel(self, cls: EventType) -> int:
        channel = self._new_channel(cls.topic, cls.schema_name, schema_bytes(cls), self._chunk)
        self._channel_of[cls] = channel
        return channel

    def _new_channel(self, topic: str, schema_name: str, data: bytes, pending: Pending) -> int:
        if self._closed:
            raise LogError(f"{self.path}: the log is closed")
        schema = Schema(
            id=len(self._schemas) + 1,
            name=schema_name,
            encoding="jsonschema",
            data=data,
        )
        channel = Channel(
            id=len(self._channels),
            topic=topic,
            message_encoding="json",
            schema_id=schema.id,
            metadata={},
        )
        self._schemas.append(schema)
        self._channels.append(channel)
        self._sequence.append(0)
        self._counts.append(0)
        # Definitions travel in the chunk of their first message, so every
        # finished chunk can be decoded with what precedes it in the file.
        pending.records.append(encode_record(schema) + encode_record(channel))
        pending.size += len(pending.records[-1])
        return channel.id

    def _finish_chunk(self, pending: Pending) -> None:
        if not pending.times:
            if not pending.records:
                # Channels without messages yet stay for the next chunk.
                self._file.flush()
            return
        packed = pack_chunk(pending, self._sequence, self._counts)
        compress = self._compress if pending is self._chunk else self._compress_side
        pending.clear()
        if self._worker is None:
            self._write_chunk(packed, compress(packed.raw))
            return
        # zstd lets go of the GIL: chunks compress on another core while the run goes on,
        # and are written in the order they were finished, so the file is the same.
        self._inflight.append((packed, self._worker.submit(compress, packed.raw)))
        self._drain(done_only=len(self._inflight) <= _IN_FLIGHT)

    def _drain(self, done_only: bool = False) -> None:
        """Write the chunks compressed in the background: all, or those done in order."""
        inflight = self._inflight
        while inflight and (not done_only or inflight[0][1].done()):
            packed, compressed = inflight.popleft()
            self._write_chunk(packed, compressed.result())

    def _write_chunk(self, packed: Packed, compressed: bytes) -> None:
        data, index = chunk_record(packed, compressed, self._compression, self._offset)
        start = index.message_start_time
        self._first_t = start if self._first_t is None else min(self._first_t, start)
        self._emit(data)
        self._chunk_indexes.append(index)
        self._file.flush()
        if self._fsync:
            os.fsync(self._file.fileno())
