"""Labels that move out of each other's way, and out of the carriers' way.

A label has a list of spots, in order of preference; `place_labels` puts
each on the first spot where it covers neither an obstacle (a carrier disc)
nor a label placed before it, once the layout of the figure is fixed (so
that sizes on screen are final). Greedy and in a fixed order, so the same
run gives the same picture.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

from matplotlib.artist import Artist
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.text import Annotation
from matplotlib.transforms import Bbox

__all__ = ["Spot", "apply_spot", "place_labels", "spots_around"]

HAlign = Literal["left", "center", "right"]
VAlign = Literal["bottom", "center", "top"]


@dataclass(frozen=True, slots=True)
class Spot:
    """Where a label may go: a point (metres), an offset from it (points) and the alignment."""

    xy: tuple[float, float]
    offset: tuple[float, float] = (0.0, 0.0)
    ha: HAlign = "center"
    va: VAlign = "center"


def spots_around(x: float, y: float, radius: float, gap: float = 2.0) -> list[Spot]:
    """Above, below, right and left of a disc, `gap` points clear of it."""
    spots = []
    for angle in (90.0, -90.0, 0.0, 180.0):
        dx, dy = round(math.cos(math.radians(angle))), round(math.sin(math.radians(angle)))
        ha, va = outward(dx, dy)
        spots.append(Spot((x + dx * radius, y + dy * radius), (dx * gap, dy * gap), ha, va))
    return spots


def outward(dx: float, dy: float) -> tuple[HAlign, VAlign]:
    """The alignment that puts a label on the side of its anchor that (dx, dy) points to."""
    if abs(dy) >= abs(dx):
        return "center", "bottom" if dy > 0 else "top"
    return ("left" if dx > 0 else "right"), "center"


def apply_spot(label: Annotation, spot: Spot) -> None:
    """Move `label` to `spot`."""
    label.xy = spot.xy
    label.xyann = spot.offset
    label.set_horizontalalignment(spot.ha)
    label.set_verticalalignment(spot.va)


def place_labels(
    fig: Figure,
    ax: Axes,
    obstacles: Sequence[Artist],
    labels: Sequence[tuple[Annotation, Sequence[Spot]]],
) -> None:
    """Put each label on its first free spot; a label with none stays on its first."""
    engine = fig.get_layout_engine()
    if engine is not None:
        engine.execute(fig)  # the axes' final place, so that extents are final too
    ax.apply_aspect()
    renderer = fig.canvas.get_renderer()  # type: ignore[attr-defined]
    placed: list[Bbox] = [artist.get_window_extent(renderer) for artist in obstacles]
    for label, spots in labels:
        box = _first_free(label, spots, placed, renderer)
        placed.append(box)


def _first_free(
    label: Annotation, spots: Sequence[Spot], placed: list[Bbox], renderer: object
) -> Bbox:
    for spot in spots:
        apply_spot(label, spot)
        box = label.get_window_extent(renderer)  # type: ignore[arg-type]
        if not any(box.overlaps(other) for other in placed):
            return box
    apply_spot(label, spots[0])
    return label.get_window_extent(renderer)  # type: ignore[arg-type]
