"""A recorded run held in memory for `spice view`: its channels and messages in time order.

The log's viewer channels and event channels are kept as recorded (payloads as
written); channels of neither kind (a topic no event type names) are left out.
A log written without viewer channels (`--no-scene`, an imported run) has its
scene drawn on the fly by a `ScenePainter` over its events, on the floor of the
scenario the caller gives (`scene_of`), as `spice run` would have drawn it.
Schemas are rebuilt from the catalog (events) and Foxglove's shipped ones
(`spice.scene.schemas`), the same bytes the writer stored.
"""

from __future__ import annotations

import os
from bisect import bisect_left
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from spice.errors import LiveError
from spice.events import schema_bytes
from spice.floor import OccupancyMap
from spice.log import ChannelInfo, LogReader
from spice.scenario import Scenario
from spice.scene import ScenePainter
from spice.scene import schema_bytes as scene_schema

__all__ = ["ChannelSpec", "Recording", "load_recording"]

SceneOf = Callable[[LogReader], tuple[Scenario | None, OccupancyMap | None]]


@dataclass(frozen=True)
class ChannelSpec:
    """One channel to advertise: topic, schema name and JSON Schema bytes."""

    topic: str
    schema_name: str
    schema: bytes


@dataclass
class Recording:
    """A run's messages in run-time order (`times`, `channels` index `specs`, `payloads`)."""

    path: Path
    clock_origin_ns: int
    specs: list[ChannelSpec] = field(default_factory=list)
    times: list[int] = field(default_factory=list)
    channels: list[int] = field(default_factory=list)
    payloads: list[bytes] = field(default_factory=list)
    events: int = 0
    """How many of the messages are events."""
    painted: bool = False
    """The scene was drawn from the events here, not read from the log."""
    _index: dict[str, int] = field(default_factory=dict, repr=False)

    @property
    def start_ns(self) -> int:
        """Run time of the first message."""
        return self.times[0]

    @property
    def end_ns(self) -> int:
        """Run time of the last message."""
        return self.times[-1]

    def at(self, t_ns: int) -> int:
        """The index of the first message at or after run time `t_ns`."""
        return bisect_left(self.times, t_ns)

    def add_channel(self, topic: str, schema_name: str, schema: bytes) -> int:
        """The index of `topic`'s channel (made the first time); a `SceneSink` method."""
        known = self._index.get(topic)
        if known is None:
            known = self._index[topic] = len(self.specs)
            self.specs.append(ChannelSpec(topic, schema_name, schema))
        return known

    def write_message(self, channel: int, t_ns: int, data: bytes) -> None:
        """Append one message at run time `t_ns`; a `SceneSink` method."""
        self.times.append(t_ns)
        self.channels.append(channel)
        self.payloads.append(data)


def load_recording(path: str | os.PathLike[str], scene_of: SceneOf) -> Recording:
    """Read the log at `path` into memory (see the module); a LiveError when it holds no
    event."""
    with LogReader(path) as log:
        recording = Recording(Path(path), log.clock_origin_ns)
        log.topics()  # a crashed file's channels are known once it has been read through
        if any(c.view for c in log.channels.values()):
            _copy(log, recording)
        else:
            _paint(log, recording, scene_of)
    _in_time_order(recording)
    if not recording.events:
        raise LiveError(f"{path}: the log holds no events; there is nothing to serve")
    return recording


def _copy(log: LogReader, into: Recording) -> None:
    schemas: dict[int, bytes | None] = {}
    for channel, t, payload in log.raw():
        schema = schemas.get(channel.id, b"")
        if schema == b"":
            schema = schemas[channel.id] = _schema(channel)
        if schema is not None:
            into.events += channel.event_type is not None
            into.write_message(into.add_channel(channel.topic, channel.schema_name, schema), t,
                               payload)  # fmt: skip


def _schema(channel: ChannelInfo) -> bytes | None:
    if channel.event_type is not None:
        return schema_bytes(channel.event_type)
    if channel.view:
        try:
            return scene_schema(channel.schema_name)
        except KeyError:
            return None  # a Foxglove type this SPICE does not know
    return None


def _paint(log: LogReader, into: Recording, scene_of: SceneOf) -> None:
    painter: ScenePainter | None = None
    for events, payloads in log.event_batches():
        for event, payload in zip(events, payloads, strict=True):
            if painter is None:  # a log without events needs no scenario
                painter = ScenePainter(into, *scene_of(log))
            painter.observe(event)
            into.events += 1
            cls = type(event)
            into.write_message(into.add_channel(cls.topic, cls.schema_name, schema_bytes(cls)),
                               event.t_ns, payload)  # fmt: skip
    if painter is not None:
        painter.finish()
    into.painted = True


def _in_time_order(into: Recording) -> None:
    """Sort the messages by time, keeping equal times as they came (a stable sort): the
    painter holds an instant's messages back until the next, and a crashed log is read
    in file order, where the scene's chunks follow the events' they overlap."""
    if all(a <= b for a, b in zip(into.times, into.times[1:], strict=False)):
        return
    order = sorted(range(len(into.times)), key=into.times.__getitem__)
    into.times = [into.times[i] for i in order]
    into.channels = [into.channels[i] for i in order]
    into.payloads = [into.payloads[i] for i in order]
