"""The player's state under Foxglove's playback requests, on a made-up recording."""

from __future__ import annotations

import threading
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import msgspec
from foxglove.websocket import PlaybackCommand, PlaybackStatus

from spice.live import Player, Recording
from spice.scene import messages as m
from spice.scene import schema_bytes

_S = 1_000_000_000
_ORIGIN = 1_700_000_000 * _S


class _Clock:
    def __init__(self) -> None:
        self.now = 100.0

    def __call__(self) -> float:
        return self.now


class _Server:
    """What the player asks of a LiveServer, recorded."""

    def __init__(self, stop: threading.Event) -> None:
        self.sent: list[tuple[int, int, bytes]] = []
        self.states: list[Any] = []
        self._stop = stop

    def channel(self, topic: str, schema_name: str, schema: bytes) -> int:
        return {"/scene/tf": 0, "/e": 1}[topic]

    def log(self, channel: int, log_time_ns: int, data: bytes) -> None:
        self.sent.append((channel, log_time_ns, data))

    def time(self, log_time_ns: int) -> None:
        pass

    def playback_state(self, state: Any) -> None:
        self.states.append(state)
        self._stop.set()

    def take_subscribed(self) -> set[str]:
        return set()


def _recording() -> Recording:
    """Ten seconds: carrier a's transform each second, an event each second."""
    rec = Recording(Path("made-up.mcap"), _ORIGIN)
    tf = rec.add_channel("/scene/tf", "foxglove.FrameTransforms",
                         schema_bytes("foxglove.FrameTransforms"))  # fmt: skip
    event = rec.add_channel("/e", "spice.test.E", b"{}")
    for s in range(11):
        t = s * _S
        rec.write_message(tf, t, m.frame_transforms(_ORIGIN + t, [("a", float(s), 0.0, 0.0)]))
        rec.write_message(event, t, b'{"t_ns": %d}' % t)
    return rec


def _request(play: bool, speed: float = 1.0, seek_s: float | None = None) -> Any:
    # The SDK's PlaybackControlRequest cannot be made in Python: one of the same fields.
    return SimpleNamespace(
        playback_command=PlaybackCommand.Play if play else PlaybackCommand.Pause,
        playback_speed=speed,
        seek_time=None if seek_s is None else _ORIGIN + round(seek_s * _S),
        request_id="r",
    )


def test_playhead_follows_the_wall_clock_at_the_speed_and_pauses() -> None:
    clock = _Clock()
    player = Player(_recording(), speed=2.0, clock=clock)
    assert player.time_range == (_ORIGIN, _ORIGIN + 10 * _S)
    clock.now += 1.5  # 3 s of run time at 2x
    state = player.control(_request(False, speed=2.0))
    assert (state.status, state.current_time) == (PlaybackStatus.Paused, _ORIGIN + 3 * _S)
    clock.now += 5  # paused: nothing moves
    state = player.control(_request(True, speed=0.5))
    assert state.current_time == _ORIGIN + 3 * _S and state.playback_speed == 0.5
    clock.now += 2  # 1 s at half speed
    assert player.control(_request(True, 0.5)).current_time == _ORIGIN + 4 * _S


def test_a_seek_is_clamped_and_said() -> None:
    player = Player(_recording(), clock=_Clock())
    state = player.control(_request(True, seek_s=99))
    assert state.did_seek and state.current_time == _ORIGIN + 10 * _S
    state = player.control(_request(False, seek_s=-5))
    assert state.did_seek and state.current_time == _ORIGIN
    assert not player.control(_request(True)).did_seek


def test_the_end_pause_stays_play_starts_again() -> None:
    stop = threading.Event()
    server = _Server(stop)
    player = Player(_recording(), speed=100.0)
    player.run(server, stop)  # type: ignore[arg-type]
    assert [s.status for s in server.states] == [PlaybackStatus.Ended]
    assert [t for c, t, _ in server.sent if c == 1] == [_ORIGIN + s * _S for s in range(11)]
    assert player.control(_request(False)).status == PlaybackStatus.Ended
    state = player.control(_request(True))
    assert (state.status, state.current_time) == (PlaybackStatus.Playing, _ORIGIN)


def test_after_a_seek_the_latest_transform_comes_first_at_the_seek_time() -> None:
    stop = threading.Event()
    server = _Server(stop)
    player = Player(_recording(), speed=100.0)
    player.control(_request(True, speed=100.0, seek_s=4.5))
    player.run(server, stop)  # type: ignore[arg-type]
    first = server.sent[0]
    assert first[:2] == (0, _ORIGIN + 4_500_000_000)
    assert msgspec.json.decode(first[2])["transforms"][0]["translation"]["x"] == 4.0
    assert [t for c, t, _ in server.sent[1:] if c == 1] == [_ORIGIN + s * _S for s in range(5, 11)]
