"""Foxglove's JSON Schemas of the message types the viewer channels use, as shipped.

The files in `spice/data/foxglove/` are foxglove-sdk's own, unchanged (their README
names the commit); a log carries them as its channels' schemas.
"""

from __future__ import annotations

import json
from functools import cache
from importlib import resources
from typing import Any

__all__ = ["SCHEMA_NAMES", "schema_bytes", "schema_of"]

#: The Foxglove types the scene writes, by the file that defines each.
SCHEMA_NAMES = ("foxglove.Grid", "foxglove.FrameTransforms", "foxglove.SceneUpdate")


@cache
def schema_bytes(name: str) -> bytes:
    """The JSON Schema of Foxglove type `name` (`foxglove.Grid`, ...) as shipped."""
    if name not in SCHEMA_NAMES:
        raise KeyError(f"{name!r} is not one of {', '.join(SCHEMA_NAMES)}")
    file = resources.files("spice") / "data" / "foxglove" / f"{name.removeprefix('foxglove.')}.json"
    return file.read_bytes()


def schema_of(name: str) -> dict[str, Any]:
    """The JSON Schema of Foxglove type `name`, parsed."""
    parsed: dict[str, Any] = json.loads(schema_bytes(name))
    return parsed
