"""A run log's viewer channels: Foxglove's well-known types, derived from the events.

`ScenePainter` writes them as a log's observer (see `spice.scene.painter`);
`spice.scene.messages` builds the messages, `spice.scene.schemas` holds
Foxglove's own JSON Schemas of them.
"""

from spice.scene.colours import STATE_COLOURS, UNKNOWN_STATE, rgba
from spice.scene.painter import ENTITIES, FLOOR, FRAMES, ScenePainter, carrier_colour
from spice.scene.schemas import SCHEMA_NAMES, schema_bytes, schema_of
from spice.scene.sink import SceneSink

__all__ = [
    "ENTITIES",
    "FLOOR",
    "FRAMES",
    "SCHEMA_NAMES",
    "STATE_COLOURS",
    "UNKNOWN_STATE",
    "ScenePainter",
    "SceneSink",
    "carrier_colour",
    "rgba",
    "schema_bytes",
    "schema_of",
]
