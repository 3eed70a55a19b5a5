"""The colour of each carrier state, one palette for every picture of a run.

Foxglove's scene (`spice.scene.painter`) and the animations (`spice render`) colour a
carrier by its state of report 3.3.1 with these, so a state looks the same wherever it
is seen: idle greys and blues, queueing yellow, at a workstation orange, green and
purple, the error red.
"""

from __future__ import annotations

__all__ = ["STATE_COLOURS", "UNKNOWN_STATE", "rgba"]

STATE_COLOURS: dict[str, str] = {
    "STARTUP": "#b0b0b0",
    "READY_FOR_TASK": "#9ad0c2",
    "FIND_WORKSTATION": "#64b5f6",
    "REGISTER_WORK": "#1565c0",
    "ENQUEUED": "#fdd835",
    "ENTER_WORKSTATION": "#fb8c00",
    "PROCESSING": "#2e7d32",
    "EXIT_WORKSTATION": "#7b1fa2",
    "ERROR": "#ff1a1a",
}
#: A state this version does not know (an imported recording's).
UNKNOWN_STATE = "#ffffff"


def rgba(hex_colour: str, alpha: float = 1.0) -> tuple[float, float, float, float]:
    """`#rrggbb` as (red, green, blue, alpha) in 0..1, to three decimals."""
    r, g, b = (int(hex_colour[i : i + 2], 16) / 255 for i in (1, 3, 5))
    return (round(r, 3), round(g, 3), round(b, 3), alpha)
