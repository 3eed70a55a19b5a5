"""A run served as it happens: its events and its scene, sent to a `LiveServer`.

`LiveObserver` is a log's second observer (`spice.log.observers`). It sees each
event just before the log writes it and sends to the server, stamped with the
log's time (clock origin plus run time):

- the event itself, as JSON on its own topic with its JSON Schema (what
  Foxglove's plots and state timelines read, as they do from the log);
- the scene, drawn by a `ScenePainter` of its own onto a `LiveSink` (the same
  painter the log's viewer channels come from, so the live scene is the log's);
- the server's time, each time the run's time moves on.

A client that subscribes to a scene topic mid-run is sent the scene as it
stands (`SceneLatch`) at the next instant, so it sees the floor and every
carrier at once instead of waiting for each to change.
"""

from __future__ import annotations

import msgspec

from spice.events import Event, EventType, schema_bytes
from spice.floor import OccupancyMap
from spice.live.latch import SceneLatch
from spice.live.server import LiveServer
from spice.scenario import Scenario
from spice.scene import ScenePainter

__all__ = ["LiveObserver", "LiveSink"]


class LiveSink:
    """A `SceneSink` onto a server: what a painter writes is sent, and latched."""

    def __init__(self, server: LiveServer, clock_origin_ns: int) -> None:
        self._server = server
        self._origin = clock_origin_ns
        self._latch = SceneLatch()
        self._channels: list[tuple[str, str]] = []
        self._ids: list[int] = []

    def add_channel(self, topic: str, schema_name: str, schema: bytes) -> int:
        """Advertise a scene channel; its id here for `write_message`."""
        self._ids.append(self._server.channel(topic, schema_name, schema))
        self._channels.append((topic, schema_name))
        return len(self._ids) - 1

    def write_message(self, channel: int, t_ns: int, data: bytes) -> None:
        """Send a scene message at run time `t_ns`, and fold it into the latch."""
        topic, schema_name = self._channels[channel]
        self._latch.feed(topic, schema_name, data)
        self._server.log(self._ids[channel], self._origin + t_ns, data)

    @property
    def clock_origin_ns(self) -> int:
        """Unix time of run time 0, ns (the log's)."""
        return self._origin

    @property
    def topics(self) -> set[str]:
        """The scene topics advertised so far."""
        return {topic for topic, _ in self._channels}

    def resend(self, t_ns: int) -> None:
        """Send the scene as it stands at run time `t_ns` (for clients that just came)."""
        unix = self._origin + t_ns
        by_topic = {topic: i for i, (topic, _) in enumerate(self._channels)}
        for topic, data in self._latch.state(unix):
            self._server.log(self._ids[by_topic[topic]], unix, data)


class LiveObserver:
    """Serve a run's events and scene on `server` as its log is written (see the module)."""

    def __init__(
        self,
        server: LiveServer,
        clock_origin_ns: int,
        scenario: Scenario | None,
        omap: OccupancyMap | None,
    ) -> None:
        self._server = server
        self._origin = clock_origin_ns
        self._sink = LiveSink(server, clock_origin_ns)
        self._painter = ScenePainter(self._sink, scenario, omap)
        self._encode = msgspec.json.Encoder().encode
        self._channel_of: dict[EventType, int] = {}
        self._now = -1

    def observe(self, event: Event) -> None:
        """Send `event`, and what it changes in the scene, at its time."""
        t = event.t_ns
        # The painter first: a new instant makes it send the last one's transforms.
        self._painter.observe(event)
        if t > self._now:
            self._now = t
            if self._server.take_subscribed() & self._sink.topics:
                self._sink.resend(t)
            self._server.time(self._origin + t)
        cls = type(event)
        channel = self._channel_of.get(cls)
        if channel is None:
            channel = self._server.channel(cls.topic, cls.schema_name, schema_bytes(cls))
            self._channel_of[cls] = channel
        self._server.log(channel, self._origin + t, self._encode(event))

    def finish(self) -> None:
        """Send what the painter still holds for the last instant."""
        self._painter.finish()
