"""The static layer of a floor plot: the occupancy map, the workstations, the queue points.

Everything is drawn in world coordinates (metres) on a given `Axes`; the
z-orders keep the map at the bottom, workstations above it and whatever the
run adds (traces, carriers) on top.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from matplotlib.artist import Artist
from matplotlib.axes import Axes
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, FancyArrowPatch, Patch, Polygon
from matplotlib.text import Annotation
from matplotlib.transforms import Affine2D

from spice.floor import CARRIER_RADIUS, FREE, GANTRY_LENGTH, OCCUPIED, UNKNOWN, OccupancyMap
from spice.report._labels import Spot, outward
from spice.scenario import Scenario, Workstation

__all__ = [
    "Z_LABEL",
    "Z_MAP",
    "Z_RUN",
    "Z_STATION",
    "draw_map",
    "draw_stations",
    "known_extent",
    "label_station",
    "legend_keys",
    "station_spots",
]

#: Layers: the map, the workstations, the run (traces, carriers), labels on top.
Z_MAP, Z_STATION, Z_RUN, Z_LABEL = 0, 2, 4, 10

_FREE_RGB = np.array([0.98, 0.98, 0.96])
_OCCUPIED_RGB = np.array([0.20, 0.21, 0.24])
_UNKNOWN_RGB = np.array([0.74, 0.74, 0.74])
_STATION_FACE = "#f3d68b"
_STATION_EDGE = "#8c6a12"
_STATION_TEXT = "#4d3a05"
_QUEUE_COLOUR = "#4a6fa5"
_START_COLOUR = "#2e7d32"
_MARGIN = 0.15


def draw_map(ax: Axes, omap: OccupancyMap) -> None:
    """The occupancy map as an image in world coordinates: free light, occupied dark."""
    data = np.asarray(omap.data, dtype=np.int16)
    # Scale-mode maps have cells 1..99: shade them between free and occupied.
    share = np.clip(data, FREE, OCCUPIED)[..., None] / OCCUPIED
    rgb = (1 - share) * _FREE_RGB + share * _OCCUPIED_RGB
    rgb[data == UNKNOWN] = _UNKNOWN_RGB
    height, width = omap.shape
    ox, oy, yaw = omap.origin
    image = ax.imshow(
        rgb,
        origin="lower",  # row 0 of the array is y = origin y
        extent=(0.0, width * omap.resolution, 0.0, height * omap.resolution),
        interpolation="nearest",
        zorder=Z_MAP,
    )
    # The origin is the pose of cell (0, 0)'s corner; a yaw turns the raster about it.
    image.set_transform(Affine2D().rotate(yaw).translate(ox, oy) + ax.transData)


def known_extent(omap: OccupancyMap) -> tuple[float, float, float, float]:
    """(x0, x1, y0, y1) around the map's known cells, for the axis limits."""
    rows, cols = np.nonzero(np.asarray(omap.data) != UNKNOWN)
    if rows.size == 0:
        rows, cols = np.array([0, omap.height - 1]), np.array([0, omap.width - 1])
    u = np.array([cols.min(), cols.max() + 1, cols.min(), cols.max() + 1], dtype=float)
    v = np.array([rows.min(), rows.min(), rows.max() + 1, rows.max() + 1], dtype=float)
    x, y = omap.raster_to_world(u, v)
    return (
        float(x.min()) - _MARGIN,
        float(x.max()) + _MARGIN,
        float(y.min()) - _MARGIN,
        float(y.max()) + _MARGIN,
    )


def draw_stations(ax: Axes, scenario: Scenario) -> None:
    """Each workstation's footprint, id and drive-through arrow; its queue points; the start."""
    for station in scenario.workstations:
        _draw_station(ax, station)
    start = scenario.start
    ax.plot(
        start.x,
        start.y,
        marker="*",
        markersize=11,
        color=_START_COLOUR,
        markeredgecolor="white",
        markeredgewidth=0.6,
        linestyle="none",
        zorder=Z_STATION + 1,
    )
    _heading_arrow(ax, start.x, start.y, start.theta, 0.35, _START_COLOUR)
    ax.annotate(
        "start",
        (start.x, start.y),
        xytext=(7, -3),
        textcoords="offset points",
        fontsize=6.5,
        color=_START_COLOUR,
        zorder=Z_STATION + 1,
    )


def legend_keys() -> list[Artist]:
    """Legend entries for what `draw_stations` draws."""
    ring: dict[str, Any] = {
        "marker": "o",
        "markerfacecolor": "none",
        "markersize": 8,
        "linestyle": "none",
    }
    return [
        Patch(facecolor=_STATION_FACE, edgecolor=_STATION_EDGE, label="workstation"),
        Line2D([], [], color=_QUEUE_COLOUR, label="queue point", **ring),
        Line2D([], [], marker="*", color=_START_COLOUR, linestyle="none", label="start"),
    ]


def label_station(ax: Axes, station: Workstation, text: str) -> Annotation:
    """Write `text` (the id, or id and state) in the footprint's half away from the queue.

    The arrow runs through the middle, so a half holds two lines; labels sit
    above the traces, on a patch of the footprint's colour, so a busy gantry
    keeps its name readable. `station_spots` lists where else it may go.
    """
    label = ax.annotate(
        text,
        station_spots(station)[0].xy,
        xytext=(0, 0),
        textcoords="offset points",
        ha="center",
        va="center",
        fontsize=6,
        color=_STATION_TEXT,
        zorder=Z_LABEL,
        bbox={"boxstyle": "square,pad=0.1", "facecolor": _STATION_FACE, "alpha": 0.85, "lw": 0},
    )
    label.set_gid(station.id)
    return label


def station_spots(station: Workstation) -> list[Spot]:
    """Where a workstation's label may go: inside, away from the queue or towards it;
    then just outside, on the side away from the queue or on the queue's side."""
    away = _away_from_queue(station)
    spots = []
    for direction in (away, away + math.pi):
        dx, dy = math.cos(direction), math.sin(direction)
        spots.append(Spot((station.x + 0.27 * dx, station.y + 0.27 * dy)))
    for direction in (away, away + math.pi):
        dx, dy = math.cos(direction), math.sin(direction)
        reach = GANTRY_LENGTH / 2
        ha, va = outward(dx, dy)
        spots.append(
            Spot((station.x + reach * dx, station.y + reach * dy), (2 * dx, 2 * dy), ha, va)
        )
    return spots


def _away_from_queue(station: Workstation) -> float:
    """The direction across the heading to the side without queue points."""
    sign = -1.0 if station.queue_side == "left" else 1.0
    return station.heading + sign * math.pi / 2


def _draw_station(ax: Axes, station: Workstation) -> None:
    geometry = station.geometry()
    ax.add_patch(
        Polygon(
            np.asarray(geometry.footprint),
            closed=True,
            facecolor=_STATION_FACE,
            edgecolor=_STATION_EDGE,
            linewidth=1.0,
            zorder=Z_STATION,
        )
    )
    entry, middle, out = geometry.entry, geometry.processing, geometry.exit
    ax.add_patch(
        FancyArrowPatch(
            (entry.x, entry.y),
            (out.x, out.y),
            arrowstyle="-|>",
            mutation_scale=9,
            color=_STATION_EDGE,
            linewidth=1.0,
            shrinkA=0,
            shrinkB=0,
            zorder=Z_STATION + 1,
        )
    )
    ax.plot(
        [entry.x, middle.x],
        [entry.y, middle.y],
        linestyle="none",
        marker="o",
        markersize=3.5,
        markerfacecolor="white",
        markeredgecolor=_STATION_EDGE,
        zorder=Z_STATION + 1,
    )
    label_station(ax, station, station.id)
    _draw_queue(ax, station)


def _draw_queue(ax: Axes, station: Workstation) -> None:
    """Static queue points: a dashed carrier-sized ring with an arrow the way it faces."""
    for slot, point in enumerate(station.geometry().queue_points):
        ax.add_patch(
            Circle(
                (point.x, point.y),
                CARRIER_RADIUS,
                fill=False,
                linestyle=(0, (2, 2)),
                edgecolor=_QUEUE_COLOUR,
                linewidth=0.7,
                zorder=Z_STATION,
            )
        )
        _heading_arrow(ax, point.x, point.y, point.theta, 0.16, _QUEUE_COLOUR)
        ax.text(
            point.x - 0.07 * math.cos(point.theta),
            point.y - 0.07 * math.sin(point.theta),
            str(slot),
            ha="center",
            va="center",
            fontsize=5,
            color=_QUEUE_COLOUR,
            zorder=Z_STATION,
        )


def _heading_arrow(ax: Axes, x: float, y: float, theta: float, length: float, colour: str) -> None:
    ax.add_patch(
        FancyArrowPatch(
            (x, y),
            (x + length * math.cos(theta), y + length * math.sin(theta)),
            arrowstyle="-|>",
            mutation_scale=6,
            color=colour,
            linewidth=0.8,
            shrinkA=0,
            shrinkB=0,
            zorder=Z_STATION + 1,
        )
    )
