"""`spice view`: a recorded run played to Foxglove, with its playback controls.

A `Player` sends a `Recording`'s messages to a `LiveServer` paced to the wall
clock at a speed, and answers Foxglove's playback control requests (play,
pause, speed, seek) from the server's thread; one lock guards its state, and
only the thread that runs `run` sends messages.

Seeking to T sends, before the messages from T on, the scene as it stood at
T: the floor, every entity standing then and each frame's latest transform
(`SceneLatch`, folded from the messages before T), all stamped T. Events are
sent from T on only: a plot or a state timeline starts again at the seek,
as Foxglove clears its panels on one. A client that subscribes mid-play is
sent the scene as it stands the same way.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable

from foxglove.websocket import (
    PlaybackCommand,
    PlaybackControlRequest,
    PlaybackState,
    PlaybackStatus,
)

from spice.live.latch import GRID, SCENE_UPDATE, TRANSFORMS, SceneLatch
from spice.live.recording import Recording
from spice.live.server import LiveServer

__all__ = ["MAX_SPEED", "MIN_SPEED", "Player", "serve_log"]

MIN_SPEED, MAX_SPEED = 0.01, 100.0
_S = 1_000_000_000
#: The longest the player sleeps before looking at its state again, s.
_WAKE_S = 0.05
_SCENE = frozenset({GRID, TRANSFORMS, SCENE_UPDATE})


class Player:
    """Play `recording` at `speed` (looping at the end if `loop`); see the module."""

    def __init__(
        self,
        recording: Recording,
        *,
        speed: float = 1.0,
        loop: bool = False,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self._rec = recording
        self._origin = recording.clock_origin_ns
        self._loop = loop
        self._clock = clock
        self._lock = threading.Condition()
        self._speed = _clamp(speed)
        self._status = PlaybackStatus.Playing
        self._scene = [spec.schema_name in _SCENE for spec in recording.specs]
        self._ids: list[int] = []
        self._position = self._next = 0
        self._anchor = (0.0, 0)
        self._latch = SceneLatch()
        self._resend = False
        self._seek(recording.start_ns)

    @property
    def time_range(self) -> tuple[int, int]:
        """The recording's first and last log times (absolute ns)."""
        return self._origin + self._rec.start_ns, self._origin + self._rec.end_ns

    def control(self, request: PlaybackControlRequest) -> PlaybackState:
        """Apply a Foxglove playback control request; the state to answer it with."""
        with self._lock:
            playing = request.playback_command == PlaybackCommand.Play
            ended = self._status == PlaybackStatus.Ended
            did_seek = request.seek_time is not None
            if request.seek_time is not None:
                self._seek(request.seek_time - self._origin)
                ended = False
            elif ended and playing:
                self._seek(self._rec.start_ns)  # play again from the start
                ended = False
            else:
                self._position = self._playhead()
            self._speed = _clamp(request.playback_speed)
            if not ended:  # a pause at the end stays there
                self._status = PlaybackStatus.Playing if playing else PlaybackStatus.Paused
            self._anchor = (self._clock(), self._position)
            self._lock.notify()
            return self._state(request.request_id, did_seek)

    def run(self, server: LiveServer, stop: threading.Event | None = None) -> None:
        """Send the recording to `server` until `stop` is set (or an interrupt)."""
        self._ids = [server.channel(s.topic, s.schema_name, s.schema) for s in self._rec.specs]
        scene_topics = {s.topic for s in self._rec.specs if s.schema_name in _SCENE}
        with self._lock:
            self._anchor = (self._clock(), self._position)  # playing starts now
        while stop is None or not stop.is_set():
            with self._lock:
                if server.take_subscribed() & scene_topics:
                    self._resend = True
                if self._resend:
                    self._send_state(server)
                if self._status == PlaybackStatus.Playing:
                    self._play(server)
                else:
                    self._lock.wait(_WAKE_S)

    # -- with the lock held --------------------------------------------------

    def _play(self, server: LiveServer) -> None:
        rec, i = self._rec, self._next
        if i >= len(rec.times):
            self._at_end(server)
            return
        now = self._playhead()
        if rec.times[i] > now:
            self._lock.wait(min(_WAKE_S, (rec.times[i] - now) / self._speed / _S))
            return
        while i < len(rec.times) and rec.times[i] <= now:
            self._send(server, i)
            i += 1
        self._next = i
        self._position = rec.times[i - 1]
        server.time(self._origin + self._position)

    def _at_end(self, server: LiveServer) -> None:
        if self._loop:
            self._seek(self._rec.start_ns)
            self._anchor = (self._clock(), self._position)
            server.playback_state(self._state(None, True))
            return
        self._status = PlaybackStatus.Ended
        self._position = self._rec.end_ns
        server.playback_state(self._state(None, False))

    def _send(self, server: LiveServer, i: int) -> None:
        rec = self._rec
        channel, data = rec.channels[i], rec.payloads[i]
        if self._scene[channel]:
            spec = rec.specs[channel]
            self._latch.feed(spec.topic, spec.schema_name, data)
        server.log(self._ids[channel], self._origin + rec.times[i], data)

    def _send_state(self, server: LiveServer) -> None:
        self._resend = False
        unix = self._origin + self._position
        channel_of = {s.topic: self._ids[i] for i, s in enumerate(self._rec.specs)}
        for topic, data in self._latch.state(unix):
            server.log(channel_of[topic], unix, data)
        server.time(unix)

    def _seek(self, t_ns: int) -> None:
        """Put the playhead at run time `t_ns` with the scene folded up to it."""
        rec = self._rec
        self._position = min(max(t_ns, rec.start_ns), rec.end_ns)
        self._next = rec.at(self._position)
        self._latch = SceneLatch()
        for i in range(self._next):
            channel = rec.channels[i]
            if self._scene[channel]:
                spec = rec.specs[channel]
                self._latch.feed(spec.topic, spec.schema_name, rec.payloads[i])
        self._anchor = (self._clock(), self._position)
        self._resend = True

    def _playhead(self) -> int:
        """Run time now: where playing has got to since the anchor, or where it stands."""
        if self._status != PlaybackStatus.Playing:
            return self._position
        wall, t = self._anchor
        ahead = t + round((self._clock() - wall) * self._speed * _S)
        return min(ahead, self._rec.end_ns)

    def _state(self, request_id: str | None, did_seek: bool) -> PlaybackState:
        return PlaybackState(
            status=self._status,
            current_time=self._origin + self._position,
            playback_speed=self._speed,
            did_seek=did_seek,
            request_id=request_id,
        )


def serve_log(
    recording: Recording,
    host: str,
    port: int,
    *,
    speed: float = 1.0,
    loop: bool = False,
    ready: Callable[[LiveServer], None] | None = None,
    stop: threading.Event | None = None,
) -> None:
    """Serve `recording` on `host`:`port` until `stop` is set or an interrupt; `ready(server)`
    is called once the server listens (to print its address)."""
    player = Player(recording, speed=speed, loop=loop)
    with LiveServer(
        host, port, name=f"spice view {recording.path.name}",
        playback_range=player.time_range, control=player.control,
    ) as server:  # fmt: skip
        if ready is not None:
            ready(server)
        player.run(server, stop)


def _clamp(speed: float) -> float:
    return min(max(speed, MIN_SPEED), MAX_SPEED)
