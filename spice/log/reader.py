"""The log reader: typed events in log-time order, from clean or crashed files.

A file closed by `LogWriter` has a summary; the reader uses its chunk indexes
to read only the chunks that hold the wanted topics and times. A file without
a valid summary (a run that crashed) is streamed from the start: every
complete record is read and the damaged tail is reported in `report`.

Decoding is batched per chunk and channel: the JSON payloads of one channel
are joined into one JSON array and decoded by msgspec in a single call.
"""

from __future__ import annotations

import os
from collections import Counter
from collections.abc import Iterable, Iterator
from types import TracebackType

from mcap.records import Metadata

from spice.errors import UsageError
from spice.events import Event
from spice.log._chunks import MessageBatch
from spice.log._file import DEFAULT_LIMIT, McapFile
from spice.log._guard import guarded
from spice.log._indexed import indexed_batches
from spice.log._records import Opcode
from spice.log._stream import leading_metadata, scan, streamed_batches
from spice.log._types import ChannelInfo, ReadReport
from spice.log.metadata import RUN, RunMetadata

__all__ = ["DEFAULT_LIMIT", "ChannelInfo", "LogReader", "ReadReport", "read_events"]

_NO_END = 1 << 64


class LogReader(McapFile):
    """Read an MCAP log written by SPICE (or any JSON-encoded MCAP file).

    Every exception a malformed file can raise is turned into a `LogError`
    naming the file and the byte offset. `max_chunk_bytes` caps a chunk's
    decompressed size and `max_record_bytes` any other record.
    """

    # -- what the file holds -------------------------------------------------

    @property
    def clean(self) -> bool:
        """Whether the file was closed cleanly (valid footer and summary)."""
        return self.report.clean

    @guarded
    def topics(self) -> dict[str, int]:
        """Message count per topic, in channel order."""
        counts = self._message_counts()
        totals: dict[str, int] = {}
        for channel in self.channels.values():
            totals[channel.topic] = totals.get(channel.topic, 0) + counts.get(channel.id, 0)
        return totals

    def require_topics(self, topics: Iterable[str]) -> dict[str, int]:
        """`topics()`, or a UsageError naming the file, the topics it lacks and those it has."""
        known = self.topics()
        missing = [t for t in topics if t not in known]
        if missing:
            raise UsageError(
                f"{self.path}: no topic {', '.join(missing)}; "
                f"the log has {', '.join(known) or 'no topics'}"
            )
        return known

    @guarded
    def time_range(self) -> tuple[int, int] | None:
        """(first, last) message time in ns of run time, or None for a file without messages."""
        span: tuple[int, int] | None
        if self._statistics is not None and self._statistics.message_count:
            span = self._statistics.message_start_time, self._statistics.message_end_time
        else:
            span = self._scan_times()
        if span is None:
            return None
        origin = self.clock_origin_ns
        return span[0] - origin, span[1] - origin

    def chunk_spans(self) -> list[tuple[int, int, int]]:
        """(first time, last time, uncompressed bytes) of each chunk of events in run time, in
        time order (the viewer channels' chunks left out).

        From the summary's chunk index: empty for a file without one (a crashed run).
        """
        if not self.report.clean:
            return []
        origin = self.clock_origin_ns
        views = {c.id for c in self.channels.values() if c.view}
        return sorted(
            (i.message_start_time - origin, i.message_end_time - origin, i.uncompressed_size)
            for i in self._chunk_indexes
            if not views or not views.issuperset(i.message_index_offsets)
        )

    @property
    def clock_origin_ns(self) -> int:
        """Unix time of run time 0, ns: the file's log times are run time plus it.

        Every time this reader takes or gives is run time; 0 for a log that names no
        origin (made before origins, or not by SPICE).
        """
        if self._origin is None:
            if self.report.clean:
                record = self.metadata().get(RUN, {})
            else:
                record = leading_metadata(self).get(RUN, {})
            self._origin = RunMetadata.decode(record, self.path).clock_origin_ns or 0
        return self._origin

    _origin: int | None = None

    @guarded
    def metadata(self) -> dict[str, dict[str, str]]:
        """Every metadata record by name (a later record of a name wins)."""
        if self._metadata is None:
            self._metadata = {}
            if self.report.clean:
                for index in self._metadata_indexes:
                    record = self._record_at(index.offset, Opcode.METADATA)
                    assert isinstance(record, Metadata)
                    self._metadata[record.name] = dict(record.metadata)
            else:
                self._scan()
        return self._metadata

    def run_metadata(self) -> RunMetadata:
        """The typed `spice.run` record (an empty one, `run_id` "", when the log has none)."""
        return RunMetadata.decode(self.metadata().get(RUN, {}), self.path)

    # -- messages ------------------------------------------------------------

    @guarded
    def events(
        self,
        topics: list[str] | None = None,
        start_ns: int | None = None,
        end_ns: int | None = None,
    ) -> Iterator[Event]:
        """Typed events in log-time order, optionally for some topics within [start, end).

        Messages on topics without an event type are counted in
        `report.unknown`, payloads that fail to decode in `report.unreadable`.
        """
        for batch in self._batches(self.event_topics(topics), start_ns, end_ns):
            yield from self._decoder.decode(batch)[0]

    @guarded
    def event_batches(
        self,
        topics: list[str] | None = None,
        start_ns: int | None = None,
        end_ns: int | None = None,
    ) -> Iterator[tuple[list[Event], list[bytes]]]:
        """What `events` yields, a chunk at a time, with the JSON payload of each event.

        The payloads are the bytes as recorded, for checks that must be byte
        for byte (a replay's digest) without encoding every event again.
        """
        for batch in self._batches(self.event_topics(topics), start_ns, end_ns):
            yield self._decoder.decode(batch)

    @guarded
    def raw(
        self,
        topics: list[str] | None = None,
        start_ns: int | None = None,
        end_ns: int | None = None,
    ) -> Iterator[tuple[ChannelInfo, int, bytes]]:
        """(channel, run time, payload bytes) in log-time order, nothing decoded."""
        origin = self.clock_origin_ns
        for batch in self._batches(topics, start_ns, end_ns):
            channels = self.channels
            for channel, t, payload in zip(
                batch.channels, batch.times, batch.payloads, strict=True
            ):
                yield channels[channel], t - origin, payload

    def __enter__(self) -> LogReader:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()

    # -- batches of messages -------------------------------------------------

    def event_topics(self, topics: list[str] | None = None) -> list[str] | None:
        """`topics`, or for all of them in a closed file every one but the viewer channels,
        whose chunks need not be read for events (None: all, nothing to leave out)."""
        if topics is not None or not self.report.clean:
            return topics
        channels = self.channels.values()
        if not any(c.view for c in channels):
            return None
        return [c.topic for c in channels if not c.view]

    def _batches(
        self, topics: list[str] | None, start_ns: int | None, end_ns: int | None
    ) -> Iterator[MessageBatch]:
        origin = self.clock_origin_ns
        start = origin if start_ns is None else origin + max(start_ns, 0)
        end = _NO_END if end_ns is None else origin + end_ns
        wanted_topics = None if topics is None else set(topics)
        if self.report.clean:
            yield from indexed_batches(self, wanted_topics, start, end)
        else:
            yield from streamed_batches(self, wanted_topics, start, end)

    # -- full scans for files without summary -------------------------------

    def _message_counts(self) -> Counter[int]:
        if self._counts is None:
            if self.report.clean and self._statistics is not None:
                self._counts = Counter(self._statistics.channel_message_counts)
            else:
                self._scan()
        assert self._counts is not None
        return self._counts

    def _scan_times(self) -> tuple[int, int] | None:
        self._message_counts()
        return self._scan_range

    def _scan(self) -> None:
        counts, metadata, self._scan_range = scan(self)
        self._counts = counts
        if self._metadata is None:
            self._metadata = metadata

    _scan_range: tuple[int, int] | None = None


def read_events(path: str | os.PathLike[str], topics: list[str] | None = None) -> list[Event]:
    """All typed events of a log (or of some topics), in log-time order."""
    with LogReader(path) as reader:
        return list(reader.events(topics))
