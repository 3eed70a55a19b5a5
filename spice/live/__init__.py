"""The live view: runs served over the Foxglove WebSocket protocol (foxglove-sdk's server).

`LiveObserver` sends a run's events and scene to a `LiveServer` while the run
happens (`spice run --live`); `serve_log` plays a recorded log with Foxglove's
playback controls (`spice view`). Importing this package imports foxglove-sdk,
so only the commands that serve import it.
"""

from spice.live.latch import SceneLatch
from spice.live.player import MAX_SPEED, MIN_SPEED, Player, serve_log
from spice.live.recording import Recording, load_recording
from spice.live.server import DEFAULT_HOST, DEFAULT_PORT, LiveServer, ws_url
from spice.live.sink import LiveObserver, LiveSink

__all__ = [
    "DEFAULT_HOST",
    "DEFAULT_PORT",
    "MAX_SPEED",
    "MIN_SPEED",
    "LiveObserver",
    "LiveServer",
    "LiveSink",
    "Player",
    "Recording",
    "SceneLatch",
    "load_recording",
    "serve_log",
    "ws_url",
]
