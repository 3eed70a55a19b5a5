"""SceneLatch: the scene as it stands, from the scene messages that went by."""

from __future__ import annotations

import json

import msgspec

from spice.live import SceneLatch
from spice.scene import messages as m

_S = 1_000_000_000
_ENC = msgspec.json.encode


def _entity(t: int, id: str, lifetime_ns: int = 0) -> dict[str, object]:
    return m.entity(t, "map", id, lifetime_ns=lifetime_ns, metadata=[("at", str(t))])


def _state(latch: SceneLatch, t: int) -> dict[str, object]:
    return {topic: json.loads(data) for topic, data in latch.state(t)}


def test_entities_are_replaced_deleted_and_expire() -> None:
    latch = SceneLatch()
    upd = "foxglove.SceneUpdate"
    latch.feed("/e", upd, _ENC({"deletions": [], "entities": [_entity(1, "a"), _entity(1, "b")]}))
    latch.feed("/e", upd, _ENC({"deletions": [], "entities": [_entity(2, "a")]}))
    latch.feed("/e", upd, _ENC({"deletions": [m.deletion(3, "b")], "entities": []}))
    latch.feed("/e", upd, _ENC({"deletions": [], "entities": [_entity(4 * _S, "mark", 2 * _S)]}))
    standing = _state(latch, 5 * _S)["/e"]["entities"]  # type: ignore[index]
    assert [(e["id"], e["timestamp"]) for e in standing] == [
        ("a", m.stamp(2)),
        ("mark", m.stamp(4 * _S)),
    ]
    # The mark's lifetime runs out at 6 s; then only "a" stands.
    assert [e["id"] for e in _state(latch, 6 * _S)["/e"]["entities"]] == ["a"]  # type: ignore[index]
    # A deletion of all (type 1) clears the topic: nothing is sent for it.
    latch.feed("/e", upd, _ENC({"deletions": [{"timestamp": m.stamp(7), "type": 1, "id": ""}],
                                "entities": []}))  # fmt: skip
    assert "/e" not in _state(latch, 8 * _S)


def test_frames_keep_each_childs_latest_and_the_floor_its_last() -> None:
    latch = SceneLatch()
    tf = "foxglove.FrameTransforms"
    latch.feed("/tf", tf, m.frame_transforms(1, [("a", 1, 1, 0), ("b", 2, 2, 0)]))
    latch.feed("/tf", tf, m.frame_transforms(2, [("a", 3, 3, 0)]))
    latch.feed("/floor", "foxglove.Grid", b'{"old": 1}')
    latch.feed("/floor", "foxglove.Grid", b'{"new": 1}')
    latch.feed("/other", "spice.fleet.Pose", b'{"t_ns": 1}')
    state = latch.state(3)
    assert [topic for topic, _ in state] == ["/floor", "/tf"]  # the floor first
    assert state[0][1] == b'{"new": 1}'
    frames = json.loads(state[1][1])["transforms"]
    assert [(f["child_frame_id"], f["translation"]["x"]) for f in frames] == [("a", 3), ("b", 2)]
