"""`spice view RUN.mcap`: a recorded run played to a real WebSocket client, with seeks."""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

from spice.events import Pose
from spice.log import LogReader, LogWriter
from tests.live.client import WORKTREE, Client, Message, free_port, interrupt, served_url, spice

_SCENE = {"foxglove.Grid", "foxglove.FrameTransforms", "foxglove.SceneUpdate"}
_S = 1_000_000_000
_PLAYING, _PAUSED, _ENDED = 0, 1, 3


def _state(
    client: Client, request_id: str, timeout: float = 5.0
) -> tuple[dict[str, Any], list[Message]]:
    """Read until the playback state answering `request_id`; it and the messages read."""
    got: list[Message] = []
    deadline = time.monotonic() + timeout
    while not any(s["request_id"] == request_id for s in client.states):
        assert time.monotonic() < deadline, client.states
        message = client.receive(deadline - time.monotonic())
        if message is not None:
            got.append(message)
    return next(s for s in client.states if s["request_id"] == request_id), got


def _watch(log: Path, *args: str) -> tuple[subprocess.Popen[str], Client]:
    proc = spice("view", str(log), "--port", str(free_port()), *args)
    client = Client(served_url(proc))
    client.wait_for_channels(_SCENE | {"spice.fleet.Pose"})
    client.subscribe_all()
    return proc, client


def test_view_plays_pauses_and_seeks_with_the_scene_right_at_the_seek(recorded: Path) -> None:
    with LogReader(recorded) as log:
        origin = log.clock_origin_ns
        raw = [(c.topic, t, payload) for c, t, payload in log.raw()]
        poses = [e for e in log.events([Pose.topic]) if isinstance(e, Pose)]
    recorded_set = {(topic, origin + t, payload) for topic, t, payload in raw}
    proc, client = _watch(recorded, "--speed", "4")
    try:
        info = client.server_info
        assert "playbackControl" in info["capabilities"]
        start, end = origin + raw[0][1], origin + raw[-1][1]
        assert info["dataStartTime"] == {"sec": start // _S, "nsec": start % _S}
        assert info["dataEndTime"] == {"sec": end // _S, "nsec": end % _S}

        played = client.messages(1.0)
        assert played and [m.log_time for m in played] == sorted(m.log_time for m in played)
        events_played = [m for m in played if not m.topic.startswith("/scene/")]
        assert events_played
        for m in events_played:  # as recorded, at the log's times
            assert (m.topic, m.log_time, m.payload) in recorded_set

        client.control(False, 4.0, None, "pause")
        state, _ = _state(client, "pause")
        assert state["status"] == _PAUSED
        client.messages(0.3)  # what was on its way

        seek = origin + 12 * _S
        client.control(False, 1.0, seek, "seek")
        state, got = _state(client, "seek")
        assert state == {"status": _PAUSED, "current_time": seek, "speed": 1.0,
                         "did_seek": True, "request_id": "seek"}  # fmt: skip
        got += client.messages(0.5)
        # Paused at the seek: only the scene as it stood then, stamped with the seek time.
        assert {m.log_time for m in got} == {seek}
        assert {m.schema_name for m in got} == _SCENE
        _check_scene_at(got, seek - origin, raw, poses)

        client.control(True, 4.0, None, "play")
        _state(client, "play")
        after = client.messages(0.6)
        assert after and all(m.log_time >= seek for m in after)
        assert max(m.log_time for m in after) > seek

        back = origin + 3 * _S
        client.control(True, 4.0, back, "back")
        state, got = _state(client, "back")
        assert state["did_seek"] and state["current_time"] == back
        got += client.messages(0.6)
        # The scene at the earlier time is sent first; everything after it is from there on.
        first = next(
            i for i, m in enumerate(got) if m.log_time == back and m.topic == "/scene/floor"
        )
        assert all(back <= m.log_time < seek for m in got[first:])
        _check_scene_at(got[first : first + 3], back - origin, raw, poses)  # floor, tf, entities
    finally:
        client.close()
        code, err = interrupt(proc)
    assert code == 0 and err.strip() == "stopped"


def _check_scene_at(messages: list[Message], t_ns: int, raw: list[Any], poses: list[Pose]) -> None:
    """The transforms sent at a seek are each frame's latest before `t_ns` (a carrier's its
    latest pose), and the entities those the log's scene updates before `t_ns` left
    standing."""
    latest: dict[str, Pose] = {}
    for pose in poses:
        if pose.t_ns < t_ns:
            latest[pose.carrier] = pose
    frames = {tf["child_frame_id"]: tf for m in messages if m.topic == "/scene/tf"
              for tf in m.json()["transforms"]}  # fmt: skip
    logged: dict[str, Any] = {}  # each frame's last transform in the log before t_ns
    for topic, t, payload in raw:
        if topic == "/scene/tf" and t < t_ns:
            logged.update({tf["child_frame_id"]: tf for tf in json.loads(payload)["transforms"]})
    assert set(frames) == set(logged) and set(latest) <= set(frames) and latest
    assert any(frame.startswith("queue/") for frame in frames)  # the queue points' frames
    for frame, tf in logged.items():
        assert frames[frame]["translation"] == tf["translation"]
    for carrier, pose in latest.items():
        at = frames[carrier]["translation"]
        assert (at["x"], at["y"]) == (round(pose.x, 3), round(pose.y, 3))
    standing: dict[str, Any] = {}
    for topic, t, payload in raw:
        if topic == "/scene/entities" and t < t_ns:
            update = json.loads(payload)
            for gone in update["deletions"]:
                standing.pop(gone["id"], None)
            standing.update({e["id"]: e for e in update["entities"]})
    unix = messages[0].log_time
    standing = {k: e for k, e in standing.items() if not _expired(e, unix)}
    sent = {e["id"]: e for m in messages if m.topic == "/scene/entities"
            for e in m.json()["entities"]}  # fmt: skip
    assert sent == standing
    assert any(k.startswith("carrier/") for k in sent) and any(
        k.startswith("station/") for k in sent
    )


def _expired(entity: dict[str, Any], unix_ns: int) -> bool:
    life = entity["lifetime"]["sec"] * _S + entity["lifetime"]["nsec"]
    born = entity["timestamp"]["sec"] * _S + entity["timestamp"]["nsec"]
    return life > 0 and born + life <= unix_ns


def test_view_draws_the_scene_of_a_log_without_viewer_channels(
    recorded: Path, recorded_bare: Path
) -> None:
    with LogReader(recorded) as log:
        origin = log.clock_origin_ns
        scene = {(c.topic, origin + t, p) for c, t, p in log.raw() if c.topic.startswith("/scene/")}
    with LogReader(recorded_bare) as log:
        assert not any(c.view for c in log.channels.values())
    proc, client = _watch(recorded_bare, "--speed", "4")
    try:
        got = client.messages(1.0)
    finally:
        client.close()
        interrupt(proc)
    drawn = [m for m in got if m.topic.startswith("/scene/")]
    assert {m.schema_name for m in drawn} == _SCENE
    # Drawn on the fly, the scene is the one `spice run` writes into the log.
    late = [m for m in drawn if m.log_time > min(x.log_time for x in drawn)]
    assert late and all((m.topic, m.log_time, m.payload) in scene for m in late)


def test_view_at_speed_ends_or_loops(recorded: Path) -> None:
    for loop in ((), ("--loop",)):
        proc, client = _watch(recorded, "--speed", "50", *loop)
        try:
            stamp = client.server_info["dataStartTime"]
            # What the server sent this client on joining (the scene as it stood) first, so
            # that the floors counted below are the seek's alone.
            client.messages(0.5)
            # From the start again, whatever played before this client came: 18.5 s at 50x.
            client.control(True, 50.0, stamp["sec"] * _S + stamp["nsec"], "go")
            went, got = _state(client, "go")
            got += client.messages(1.5)
        finally:
            client.close()
            interrupt(proc)
        later = client.states[client.states.index(went) + 1 :]
        floors = [m for m in got if m.topic == "/scene/floor"]
        if loop:  # each new start is a seek, with the scene sent again
            assert later and all(s["did_seek"] and s["status"] == _PLAYING for s in later)
            assert len(floors) >= 2
        else:
            assert [s["status"] for s in later] == [_ENDED]
            assert len(floors) == 1


def test_view_refuses_a_log_without_events_and_bad_options(tmp_path: Path) -> None:
    empty = tmp_path / "empty.mcap"
    LogWriter(empty).close()
    assert _view(str(empty)) == (
        2,
        [f"spice: error: {empty}: the log holds no events; there is nothing to serve"],
    )
    assert _view(str(tmp_path / "missing.mcap"))[0] == 2
    code, lines = _view(str(empty), "--speed", "0")
    assert code == 2 and len(lines) == 1 and "--speed 0 is not a speed" in lines[0]
    code, lines = _view(str(empty), "--port", "70000")
    assert code == 2 and len(lines) == 1 and "'70000' is not a port" in lines[0]


def _view(*args: str) -> tuple[int, list[str]]:
    import os

    env = dict(os.environ, PYTHONPATH=str(WORKTREE))
    result = subprocess.run([sys.executable, "-m", "spice", "view", *args], capture_output=True,
                            text=True, env=env, timeout=60)  # fmt: skip
    return result.returncode, result.stderr.strip().splitlines()


def test_every_topic_of_the_layout_is_served(recorded: Path) -> None:
    # The layout in docs/ plots and times topics; `spice view` advertises every one the log has.
    layout = json.dumps(json.loads((WORKTREE / "docs" / "foxglove-layout.json").read_text()))
    with LogReader(recorded) as log:
        named = {topic for topic in log.topics() if f'"{topic}' in layout}
    assert {"/fleet/pose", "/fleet/state_changed", "/scene/entities", "/scene/floor"} <= named
    proc, client = _watch(recorded, "--speed", "4")
    try:
        assert named <= {c["topic"] for c in client.channels.values()}
    finally:
        client.close()
        interrupt(proc)
