"""The scene as it stands: what a viewer that joins (or seeks) late must be sent.

The viewer channels send most things once: the floor at the start, a
workstation or a carrier's footprint when its state changes, a transform per
pose instant. A client that subscribes mid-run, or seeks in a recorded one,
would see an empty floor until each came again. A `SceneLatch` folds the scene
messages as they go by and gives back the least that redraws the scene at an
instant: the latest floor, one `SceneUpdate` with every entity still standing
(deleted ones and those whose lifetime ran out left out) and one
`FrameTransforms` with each frame's latest transform.
"""

from __future__ import annotations

from typing import Any

import msgspec

__all__ = ["GRID", "SCENE_UPDATE", "TRANSFORMS", "SceneLatch"]

GRID = "foxglove.Grid"
TRANSFORMS = "foxglove.FrameTransforms"
SCENE_UPDATE = "foxglove.SceneUpdate"
_S = 1_000_000_000
#: foxglove.SceneEntityDeletion types.
_MATCHING_ID, _ALL = 0, 1


def _ns(stamp: Any) -> int:
    return int(stamp["sec"]) * _S + int(stamp["nsec"])


class SceneLatch:
    """The latest state of each scene topic fed to it (see the module)."""

    def __init__(self) -> None:
        self._decode = msgspec.json.Decoder().decode
        self._encode = msgspec.json.Encoder().encode
        self._floors: dict[str, bytes] = {}
        self._frames: dict[str, dict[str, Any]] = {}
        self._entities: dict[str, dict[str, dict[str, Any]]] = {}

    def feed(self, topic: str, schema_name: str, data: bytes) -> None:
        """Fold one message of `topic` (a message of another schema is ignored)."""
        if schema_name == GRID:
            self._floors[topic] = data
        elif schema_name == TRANSFORMS:
            frames = self._frames.setdefault(topic, {})
            for transform in self._decode(data)["transforms"]:
                frames[transform["child_frame_id"]] = transform
        elif schema_name == SCENE_UPDATE:
            self._update(self._entities.setdefault(topic, {}), self._decode(data))

    def state(self, unix_ns: int) -> list[tuple[str, bytes]]:
        """(topic, payload) that redraw the scene at `unix_ns`: floors first, then the
        transforms, then the entities standing then; nothing for an empty topic."""
        out = list(self._floors.items())
        for topic, frames in self._frames.items():
            if frames:
                out.append((topic, self._encode({"transforms": list(frames.values())})))
        for topic, entities in self._entities.items():
            standing = [e for e in entities.values() if not _expired(e, unix_ns)]
            if standing:
                out.append((topic, self._encode({"deletions": [], "entities": standing})))
        return out

    @staticmethod
    def _update(entities: dict[str, dict[str, Any]], update: dict[str, Any]) -> None:
        # Foxglove applies a message's deletions before its entities.
        for deletion in update["deletions"]:
            if deletion["type"] == _ALL:
                entities.clear()
            elif deletion["type"] == _MATCHING_ID:
                entities.pop(deletion["id"], None)
        for entity in update["entities"]:
            entities[entity["id"]] = entity


def _expired(entity: dict[str, Any], unix_ns: int) -> bool:
    lifetime = _ns(entity["lifetime"])
    return lifetime > 0 and _ns(entity["timestamp"]) + lifetime <= unix_ns
