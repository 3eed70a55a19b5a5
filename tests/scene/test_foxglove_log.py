"""A run log opens in Foxglove natively: its viewer channels are Foxglove's own types,
valid against Foxglove's JSON Schemas, read back with the plain `mcap` library."""

from __future__ import annotations

import json
from collections import defaultdict
from pathlib import Path
from typing import Any

import jsonschema
import pytest
from mcap.reader import make_reader

from spice.events import Pose, QueueMoved, StateChanged
from spice.kernel.config import RunConfig
from spice.log import LogReader
from spice.runtime.assemble import scenario_of
from spice.runtime.replay import replay
from spice.runtime.simulation import simulate
from spice.scene import ENTITIES, FLOOR, FRAMES, SCHEMA_NAMES, schema_bytes

_S = 1_000_000_000
ROOT = Path(__file__).resolve().parents[2]


def _messages(path: Path) -> list[tuple[str, str, bytes, int, dict[str, Any]]]:
    """(topic, schema name, schema data, log time, decoded JSON) of every message."""
    out = []
    with open(path, "rb") as f:
        for schema, channel, message in make_reader(f).iter_messages(log_time_order=True):
            assert schema is not None
            out.append(
                (
                    channel.topic,
                    schema.name,
                    schema.data,
                    message.log_time,
                    json.loads(message.data),
                )
            )
    return out


def test_the_viewer_channels_validate_against_foxglove_schemas(fpsp_dq: Path) -> None:
    messages = _messages(fpsp_dq)
    by_topic: dict[str, list[dict[str, Any]]] = defaultdict(list)
    validators = {
        name: jsonschema.Draft202012Validator(json.loads(schema_bytes(name)))
        for name in SCHEMA_NAMES
    }
    for topic, name, data, _, body in messages:
        if not topic.startswith("/scene/"):
            continue
        # The schema in the log is Foxglove's file as shipped, byte for byte.
        assert data == (ROOT / "spice/data/foxglove" / f"{name.split('.')[1]}.json").read_bytes()
        validators[name].validate(body)
        by_topic[topic].append(body)
    assert {t: len(v) > 0 for t, v in by_topic.items()} == {
        FLOOR: True,
        FRAMES: True,
        ENTITIES: True,
    }
    assert len(by_topic[FLOOR]) == 1
    entity_ids = {e["id"] for u in by_topic[ENTITIES] for e in u["entities"]}
    assert {f"carrier/polybot0{i}" for i in range(1, 6)} <= entity_ids
    assert {"station/lid_cell", "queue/lid_cell/0"} <= entity_ids
    assert any(i.startswith("plan/") for i in entity_ids)


def test_a_schema_violation_would_be_caught() -> None:
    # The check above can fail: Foxglove's schema refuses a frame without its parent.
    schema = json.loads(schema_bytes("foxglove.FrameTransforms"))
    bad = {"transforms": [{"timestamp": {"sec": 1, "nsec": 0}, "child_frame_id": "a"}]}
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate(bad, schema)


def test_log_times_are_epoch_times_and_events_keep_run_time(fpsp_dq: Path) -> None:
    with LogReader(fpsp_dq) as log:
        origin = log.clock_origin_ns
        meta = log.run_metadata()
        first, last = log.time_range() or (0, 0)
    assert origin == meta.clock_origin_ns and origin > 1_700_000_000 * _S
    assert meta.created_at is not None and origin // _S == _unix(meta.created_at)
    assert first == 0 and last > 60 * _S  # the reader speaks run time
    for topic, _, _, log_time, body in _messages(fpsp_dq):
        if topic.startswith("/scene/"):
            stamps = [body["timestamp"]] if "timestamp" in body else []
            stamps += [t["timestamp"] for t in body.get("transforms", [])]
            stamps += [e["timestamp"] for e in body.get("entities", [])]
            assert all(s["sec"] * _S + s["nsec"] == log_time for s in stamps), topic
        else:
            assert log_time == origin + body["t_ns"], topic


def test_frames_follow_every_pose_and_queue_move_and_carriers_their_state(fpsp_dq: Path) -> None:
    with LogReader(fpsp_dq) as log:
        origin = log.clock_origin_ns
        poses = [e for e in log.events(["/fleet/pose"]) if isinstance(e, Pose)]
        states = [e for e in log.events(["/fleet/state_changed"]) if isinstance(e, StateChanged)]
        moves = [e for e in log.events(["/production/queue_moved"]) if isinstance(e, QueueMoved)]
    stations = scenario_of(RunConfig(strategy="fpsp-dq")).workstations
    expected: dict[int, dict[str, tuple[float, float]]] = defaultdict(dict)
    for station in stations:
        for slot, point in enumerate(station.geometry().queue_points):
            expected[0][f"queue/{station.id}/{slot}"] = (round(point.x, 3), round(point.y, 3))
    for p in poses:
        expected[p.t_ns][p.carrier] = (round(p.x, 3), round(p.y, 3))
    for q in moves:
        expected[q.t_ns][f"queue/{q.workstation}/{q.slot}"] = (round(q.x, 3), round(q.y, 3))
    assert any(q.t_ns > 0 for q in moves)  # the dynamic points moved during the run
    seen: dict[int, dict[str, tuple[float, float]]] = {}
    last_state: dict[str, str] = {}
    for topic, _, _, log_time, body in _messages(fpsp_dq):
        if topic == FRAMES:
            children = [t["child_frame_id"] for t in body["transforms"]]
            assert len(children) == len(set(children))  # one pose per frame and instant
            seen[log_time - origin] = {
                t["child_frame_id"]: (t["translation"]["x"], t["translation"]["y"])
                for t in body["transforms"]
            }
            assert all(t["parent_frame_id"] == "map" for t in body["transforms"])
        elif topic == ENTITIES:
            for e in body["entities"]:
                if e["id"].startswith("carrier/"):
                    last_state[e["frame_id"]] = dict(
                        (kv["key"], kv["value"]) for kv in e["metadata"]
                    )["state"]
    assert seen == expected
    carriers = {p.carrier for p in poses}
    final = {s.source: s.new for s in states if s.source in carriers}
    assert last_state == final


def test_the_scene_changes_no_decision(fpsp_dq: Path, tmp_path: Path) -> None:
    plain = tmp_path / "plain.mcap"
    simulate(RunConfig(strategy="fpsp-dq", carriers=5, duration_s=60, seed=3), plain, scene=False)
    with LogReader(plain) as log:
        assert not [t for t in log.topics() if t.startswith("/scene/")]
    painted, bare = replay(fpsp_dq), replay(plain)
    assert painted.complete and bare.complete
    assert painted.digest == bare.digest
    with LogReader(fpsp_dq) as a, LogReader(plain) as b:
        assert list(a.events()) == list(b.events())
        # The viewer channels are in chunks of their own, which reading events skips.
        assert not a.report.unknown and not a.report.views


def _unix(iso: str) -> int:
    from datetime import datetime

    return int(datetime.fromisoformat(iso).timestamp())


def test_each_carrier_is_drawn_in_the_state_it_is_in_then(fpsp_dq: Path) -> None:
    with LogReader(fpsp_dq) as log:
        origin = log.clock_origin_ns
        states = [e for e in log.events(["/fleet/state_changed"]) if isinstance(e, StateChanged)]
    drawn = 0
    for topic, _, _, log_time, body in _messages(fpsp_dq):
        if topic != ENTITIES:
            continue
        t = log_time - origin
        for e in body["entities"]:
            if not e["id"].startswith("carrier/"):
                continue
            carrier = e["frame_id"]
            then = [s.new for s in states if s.source == carrier and s.t_ns <= t]
            state = {kv["key"]: kv["value"] for kv in e["metadata"]}["state"]
            assert state == (then[-1] if then else "STARTUP"), (carrier, t)
            drawn += 1
    assert drawn > 15
