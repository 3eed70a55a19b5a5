"""JSON Schemas derived from the event types, for MCAP `jsonschema` channels."""

from __future__ import annotations

from functools import cache
from typing import Any

import msgspec

from spice.events._base import EventType

__all__ = ["json_schema", "schema_bytes"]


@cache
def json_schema(cls: EventType) -> dict[str, Any]:
    """The self-contained JSON Schema (draft 2020-12) of one event type.

    The type's own definition is the top-level object, so tools that do not
    follow a top-level `$ref` (some viewers) still see its properties; nested
    structs stay in `$defs`.
    """
    (_,), components = msgspec.json.schema_components([cls], ref_template="#/$defs/{name}")
    top = dict(components.pop(cls.__name__))
    top["title"] = cls.schema_name
    doc = (cls.__doc__ or "").strip().split("\n\n")[0]
    top["description"] = " ".join(doc.split())
    schema: dict[str, Any] = {"$schema": "https://json-schema.org/draft/2020-12/schema", **top}
    if components:
        schema["$defs"] = components
    return schema


@cache
def schema_bytes(cls: EventType) -> bytes:
    """The schema of `cls` as canonical JSON bytes (sorted keys, compact)."""
    return msgspec.json.encode(json_schema(cls), order="sorted")
