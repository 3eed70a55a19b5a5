"""A Foxglove WebSocket client written from the protocol's text, to watch the live commands.

It speaks the protocol directly (JSON text frames for serverInfo, advertise and
subscribe; little-endian binary frames for the rest: opcode 1 message data =
subscription id u32, log time u64, payload; 2 time = u64; 5 playback state;
client opcode 3 playback control request), so the tests check what goes over
the wire, not what foxglove-sdk says it sends.
"""

from __future__ import annotations

import contextlib
import json
import os
import signal
import socket
import struct
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import jsonschema
from websockets.sync.client import ClientConnection, connect

SUBPROTOCOL = "foxglove.sdk.v1"
WORKTREE = Path(__file__).resolve().parents[2]
_MESSAGE, _TIME, _PLAYBACK_STATE = 1, 2, 5
_PLAYBACK_CONTROL = 3


def free_port() -> int:
    """A TCP port nothing listens on now (bound to port 0 and released)."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port: int = s.getsockname()[1]
        return port


def spice(*args: str) -> subprocess.Popen[str]:
    """`spice ARGS` in a subprocess with this worktree's code, its stdout a pipe."""
    env = dict(os.environ, PYTHONPATH=str(WORKTREE), PYTHONUNBUFFERED="1")
    return subprocess.Popen(
        [sys.executable, "-m", "spice", *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
    )


def served_url(proc: subprocess.Popen[str]) -> str:
    """The ws:// address the command prints before it serves."""
    assert proc.stdout is not None
    line = proc.stdout.readline()
    assert "ws://" in line, (line, proc.stderr.read() if proc.stderr else "")
    return "ws://" + line.split("ws://", 1)[1].split()[0]


def interrupt(proc: subprocess.Popen[str], timeout: float = 10.0) -> tuple[int, str]:
    """Ctrl-C the command; its exit code and stderr."""
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=timeout)
    return proc.returncode, err


@dataclass
class Message:
    """One message data frame: the channel it came on, its log time and payload."""

    channel: dict[str, Any]
    log_time: int
    payload: bytes

    @property
    def topic(self) -> str:
        return str(self.channel["topic"])

    @property
    def schema_name(self) -> str:
        return str(self.channel["schemaName"])

    def json(self) -> Any:
        return json.loads(self.payload)


class Client:
    """A connected client: `server_info`, the `channels` advertised so far, and what came."""

    def __init__(self, url: str, timeout: float = 15.0) -> None:
        deadline = time.monotonic() + timeout
        self._stack = contextlib.ExitStack()
        while True:
            try:
                self.ws: ClientConnection = self._stack.enter_context(
                    connect(
                        url,
                        subprotocols=[SUBPROTOCOL],
                        max_size=None,
                        open_timeout=2,
                        close_timeout=0.5,
                    )
                )
                break
            except OSError:
                if time.monotonic() > deadline:
                    raise
                time.sleep(0.1)
        self.server_info: dict[str, Any] = {}
        self.channels: dict[int, dict[str, Any]] = {}
        self.subscriptions: dict[int, dict[str, Any]] = {}
        self.times: list[int] = []
        self.states: list[dict[str, Any]] = []
        self._validators: dict[int, jsonschema.protocols.Validator] = {}

    def close(self) -> None:
        self._stack.close()

    def wait_for_channels(self, schema_names: set[str], timeout: float = 15.0) -> None:
        """Read until channels of every one of `schema_names` are advertised."""
        deadline = time.monotonic() + timeout
        while not schema_names <= {c["schemaName"] for c in self.channels.values()}:
            assert time.monotonic() < deadline, sorted(c["topic"] for c in self.channels.values())
            self.receive(deadline - time.monotonic())

    def subscribe_all(self) -> None:
        """Subscribe to every channel advertised so far (subscription id = channel id + 1).

        foxglove-sdk can advertise a new channel a moment before it accepts subscriptions to
        it ("unknown channel"), so the frames of a short while are read first."""
        self.messages(0.3)
        subscriptions = []
        for channel_id, channel in self.channels.items():
            if channel_id + 1 not in self.subscriptions:
                self.subscriptions[channel_id + 1] = channel
                subscriptions.append({"id": channel_id + 1, "channelId": channel_id})
        self.ws.send(json.dumps({"op": "subscribe", "subscriptions": subscriptions}))

    def receive(self, timeout: float) -> Message | None:
        """The next frame handled; a message data frame is returned (validated against its
        channel's schema), anything else recorded and None returned."""
        frame = self.ws.recv(timeout=max(timeout, 0.01))
        if isinstance(frame, str):
            self._text(json.loads(frame))
            return None
        opcode = frame[0]
        if opcode == _MESSAGE:
            subscription, log_time = struct.unpack_from("<IQ", frame, 1)
            message = Message(self.subscriptions[subscription], log_time, bytes(frame[13:]))
            self._validator(message.channel).validate(message.json())
            return message
        if opcode == _TIME:
            self.times.append(struct.unpack_from("<Q", frame, 1)[0])
        elif opcode == _PLAYBACK_STATE:
            self.states.append(_playback_state(bytes(frame[1:])))
        return None

    def messages(self, seconds: float) -> list[Message]:
        """The message data frames of the next `seconds`."""
        out: list[Message] = []
        deadline = time.monotonic() + seconds
        while (left := deadline - time.monotonic()) > 0:
            try:
                message = self.receive(left)
            except TimeoutError:
                break
            if message is not None:
                out.append(message)
        return out

    def control(self, play: bool, speed: float, seek_ns: int | None, request_id: str) -> None:
        """Send a playback control request (client binary opcode 3)."""
        rid = request_id.encode()
        frame = struct.pack(
            "<BBfBQI", _PLAYBACK_CONTROL, 0 if play else 1, speed, seek_ns is not None,
            seek_ns or 0, len(rid),
        ) + rid  # fmt: skip
        self.ws.send(frame)

    def _text(self, message: dict[str, Any]) -> None:
        if message["op"] == "serverInfo":
            self.server_info = message
        elif message["op"] == "advertise":
            for channel in message["channels"]:
                self.channels[channel["id"]] = channel

    def _validator(self, channel: dict[str, Any]) -> jsonschema.protocols.Validator:
        found = self._validators.get(channel["id"])
        if found is None:
            assert channel["encoding"] == "json" and channel["schemaEncoding"] == "jsonschema"
            schema = json.loads(channel["schema"])
            found = jsonschema.validators.validator_for(schema)(schema)
            self._validators[channel["id"]] = found
        return found


def _playback_state(data: bytes) -> dict[str, Any]:
    status, current, speed, did_seek, n = struct.unpack_from("<BQfBI", data)
    rid = data[18 : 18 + n].decode()
    return {"status": status, "current_time": current, "speed": speed,
            "did_seek": bool(did_seek), "request_id": rid}  # fmt: skip
