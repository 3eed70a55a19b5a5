"""foxglove-sdk's WebSocket server, as the live view uses it.

Each `LiveServer` has its own foxglove `Context`, so its channels reach this server
only (and nothing SPICE logs elsewhere reaches it). The server's threads call the
listener; what they learn is handed to the thread that publishes (`take_subscribed`,
the `control` callback), which alone logs messages.
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from types import TracebackType

import foxglove
from foxglove.websocket import (
    Capability,
    ChannelView,
    Client,
    PlaybackControlRequest,
    PlaybackState,
    ServerListener,
)

from spice.errors import LiveError

__all__ = ["DEFAULT_HOST", "DEFAULT_PORT", "LiveServer", "ws_url"]

DEFAULT_HOST = "127.0.0.1"
#: Foxglove's own default port for a WebSocket connection.
DEFAULT_PORT = 8765
#: Messages buffered per client before the oldest is dropped: a few seconds of a run.
_BACKLOG = 4096

Control = Callable[[PlaybackControlRequest], PlaybackState]


def ws_url(host: str, port: int) -> str:
    """The ws:// address of a server on `host` and `port` (an IPv6 host in brackets)."""
    shown = f"[{host}]" if ":" in host else host
    return f"ws://{shown}:{port}"


class _Listener(ServerListener):
    def __init__(self, control: Control | None) -> None:
        self._lock = threading.Lock()
        self._subscribed: set[str] = set()
        self._control = control

    def on_subscribe(self, client: Client, channel: ChannelView) -> None:
        with self._lock:
            self._subscribed.add(channel.topic)

    def on_playback_control_request(
        self, playback_control_request: PlaybackControlRequest
    ) -> PlaybackState | None:
        if self._control is None:
            return None
        return self._control(playback_control_request)

    def take(self) -> set[str]:
        with self._lock:
            topics, self._subscribed = self._subscribed, set()
        return topics


class LiveServer:
    """A running Foxglove WebSocket server on `host`:`port` (0: any free port).

    `playback_range` (log times, ns) and `control` make it a player that
    Foxglove's playback controls drive (`spice view`); without them it serves a
    run as it happens. Use as a context manager, or call `stop()`.
    """

    def __init__(
        self,
        host: str = DEFAULT_HOST,
        port: int = DEFAULT_PORT,
        *,
        name: str = "spice",
        playback_range: tuple[int, int] | None = None,
        control: Control | None = None,
    ) -> None:
        self.host = host
        self._context = foxglove.Context()
        self._listener = _Listener(control)
        self._channels: list[foxglove.Channel] = []
        self._by_topic: dict[str, int] = {}
        capabilities = [Capability.Time]
        if playback_range is not None:
            capabilities.append(Capability.PlaybackControl)
        try:
            self._server = foxglove.start_server(
                name=name, host=host, port=port, capabilities=capabilities,
                server_listener=self._listener, context=self._context,
                playback_time_range=playback_range, message_backlog_size=_BACKLOG,
            )  # fmt: skip
        except RuntimeError as err:
            why = str(err).removeprefix("FoxgloveError: ")
            raise LiveError(
                f"cannot serve on {host}:{port}: {why}; choose another port or host"
            ) from None
        self.port = self._server.port
        self._stopped = False

    @property
    def url(self) -> str:
        """The address Foxglove connects to ("Open connection" -> Foxglove WebSocket)."""
        return ws_url(self.host, self.port)

    def app_url(self) -> str | None:
        """A Foxglove web app link that opens this server, if the SDK gives one."""
        return self._server.app_url()

    def channel(self, topic: str, schema_name: str, schema: bytes) -> int:
        """The id of the JSON channel on `topic` (advertised the first time it is asked for)."""
        known = self._by_topic.get(topic)
        if known is not None:
            return known
        described = foxglove.Schema(name=schema_name, encoding="jsonschema", data=schema)
        self._channels.append(
            foxglove.Channel(
                topic, schema=described, message_encoding="json", context=self._context
            )
        )
        self._by_topic[topic] = len(self._channels) - 1
        return len(self._channels) - 1

    def log(self, channel: int, log_time_ns: int, data: bytes) -> None:
        """Send one message of `channel` to its subscribers, stamped `log_time_ns`."""
        self._channels[channel].log(data, log_time=log_time_ns)

    def time(self, log_time_ns: int) -> None:
        """Tell the clients the server's current time (the run's, as a log time)."""
        self._server.broadcast_time(log_time_ns)

    def playback_state(self, state: PlaybackState) -> None:
        """Tell the clients the player's state changed without their asking (the end)."""
        self._server.broadcast_playback_state(state)

    def take_subscribed(self) -> set[str]:
        """The topics clients subscribed to since the last call."""
        return self._listener.take()

    def stop(self) -> None:
        """Close every connection and stop serving (again: nothing)."""
        if not self._stopped:
            self._stopped = True
            self._server.stop()

    def __enter__(self) -> LiveServer:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.stop()
