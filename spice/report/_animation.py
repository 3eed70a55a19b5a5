"""Frames of a run on its floor: the static floor drawn once, the moving parts per frame.

`FloorAnimation` draws the map, workstations, queue points, title and legend
once and keeps that picture (the Agg canvas's background); each frame
restores it and draws only the artists that move (carriers, trails, plans,
labels, workstation states, dynamic queue points, the clock), updated in
place with `set_data` and the like. The layout is fixed after the first
draw, so every frame has the same size and the same axes.

Carriers are coloured by state (the legend names each state's colour) and
carry their number; a carrier's trail and plan are in its own colour, the
one `spice plot` gives it.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import numpy.typing as npt
from matplotlib.artist import Artist
from matplotlib.axes import Axes
from matplotlib.colors import to_rgb
from matplotlib.lines import Line2D
from matplotlib.patches import Circle
from matplotlib.text import Annotation

from spice.events import RunStarted
from spice.events.kinds import CARRIER_STATES
from spice.floor import CARRIER_RADIUS
from spice.report._floor import Z_LABEL, Z_RUN, legend_keys
from spice.report._floorfold import FloorFrame, QueuePointAt
from spice.report._runview import CarrierAt
from spice.report._snapshot import arrange_labels
from spice.report.floorplot import _figure, carrier_colours
from spice.scenario import Scenario
from spice.scene.colours import STATE_COLOURS, UNKNOWN_STATE

__all__ = ["STATE_COLOURS", "VIDEO_FIGSIZE", "FloorAnimation", "video_title"]

#: Inches; smaller than a plot's so that labels stay legible at a video's few pixels.
VIDEO_FIGSIZE = (8.0, 5.0)
_UNKNOWN_STATE = UNKNOWN_STATE
_DYNAMIC_QUEUE = "#1f5fa8"
_FONT = 7.5


class _CarrierArtists:
    """What draws one carrier: trail, plan, goal, disc, heading tick and label."""

    def __init__(self, ax: Axes, carrier: str, colour: str) -> None:
        self.trail = _line(ax, color=colour, linewidth=1.0, alpha=0.45, zorder=Z_RUN)
        self.plan = _line(ax, color=colour, linestyle=(0, (3, 2)), linewidth=1.3, zorder=Z_RUN + 1)
        self.dots = _line(ax, color=colour, marker=".", markersize=3.5, linestyle="none",
                          zorder=Z_RUN + 1)  # fmt: skip
        # Above the labels: the goal of an entering carrier lies in the workstation's footprint.
        self.goal = _line(ax, marker="s", markersize=6, markerfacecolor="none",
                          markeredgecolor=colour, markeredgewidth=1.3, linestyle="none",
                          zorder=Z_LABEL + 1)  # fmt: skip
        self.disc = Circle((0.0, 0.0), CARRIER_RADIUS, edgecolor="black", linewidth=0.8,
                           zorder=Z_RUN + 2, animated=True)  # fmt: skip
        self.disc.set_gid(carrier)
        ax.add_patch(self.disc)
        self.heading = _line(ax, color="black", linewidth=1.6, zorder=Z_RUN + 3)
        self.label = ax.annotate(
            _short(carrier),
            (0.0, 0.0),
            xytext=(0, 0),
            textcoords="offset points",
            fontsize=_FONT,
            fontweight="bold",
            color=colour,
            zorder=Z_LABEL - 1,
            animated=True,
            annotation_clip=False,
            bbox={"boxstyle": "round,pad=0.12", "facecolor": "white", "alpha": 0.85, "lw": 0},
        )
        self.label.set_gid(f"carrier:{carrier}")

    def artists(self) -> list[Artist]:
        return [self.trail, self.plan, self.dots, self.goal, self.disc, self.heading, self.label]

    def show(self, at: CarrierAt, trail: tuple[npt.NDArray[np.float64], ...]) -> None:
        """Put the carrier at `at`: pose, state colour, trail and the rest of its plan."""
        self.trail.set_data(trail[0], trail[1])
        plan_x = [p[0] for p in at.plan]
        plan_y = [p[1] for p in at.plan]
        self.plan.set_data(plan_x, plan_y)
        self.dots.set_data(plan_x, plan_y)
        self.goal.set_data(plan_x[-1:], plan_y[-1:])
        self.disc.set_center((at.x, at.y))
        self.disc.set_facecolor(STATE_COLOURS.get(at.state, _UNKNOWN_STATE))
        tip = (
            at.x + CARRIER_RADIUS * math.cos(at.theta),
            at.y + CARRIER_RADIUS * math.sin(at.theta),
        )
        self.heading.set_data([at.x, tip[0]], [at.y, tip[1]])
        for artist in self.artists():
            artist.set_visible(True)

    def hide(self) -> None:
        for artist in self.artists():
            artist.set_visible(False)


class FloorAnimation:
    """The floor of one run as a sequence of RGB frames, one `draw` per frame time."""

    def __init__(
        self,
        scene: Scenario,
        carriers: list[str],
        title: str,
        dpi: float,
        *,
        stepped: bool,
        dynamic_queues: bool,
    ) -> None:
        self.scene = scene
        self._stepped = stepped
        self.fig, self.ax = _figure(scene, VIDEO_FIGSIZE)
        self.fig.set_dpi(dpi)
        self.ax.set_title(title, fontsize=_FONT + 0.5, loc="left")
        self._colours = carrier_colours(carriers)
        self._carriers: dict[str, _CarrierArtists] = {}
        for carrier in carriers:
            self._carrier(carrier)
        ids = {ws.id for ws in scene.workstations}
        self._stations: dict[str, Annotation] = {
            gid: t
            for t in self.ax.texts
            if isinstance(t, Annotation) and (gid := t.get_gid()) is not None and gid in ids
        }
        for label in self._stations.values():
            label.set_animated(True)
            label.set_annotation_clip(False)  # inside the axes by construction; checks cost
            label.set_fontsize(_FONT - 1)
        self._queue: dict[tuple[str, int], tuple[Circle, Line2D]] = {}
        self.clock = self.ax.text(
            0.99, 0.985, "t = 0000.0 s", transform=self.ax.transAxes, ha="right", va="top",
            fontsize=_FONT + 2.5, fontweight="bold", zorder=Z_LABEL + 2, animated=True,
            bbox={"boxstyle": "round,pad=0.25", "facecolor": "white", "alpha": 0.9, "lw": 0.5},
        )  # fmt: skip
        self.ax.legend(
            handles=self._legend(dynamic_queues), loc="upper left", bbox_to_anchor=(1.01, 1.0),
            fontsize=_FONT - 0.5, frameon=False, handlelength=1.6, labelspacing=0.35,
        )  # fmt: skip
        # The layout is fixed here: the first draw places the axes and legend for good.
        for _ in range(2):  # constrained layout settles in two passes with a wide legend
            self.fig.canvas.draw()
        self.fig.set_layout_engine("none")
        self.fig.canvas.draw()
        self._floor = self.fig.canvas.copy_from_bbox(self.fig.bbox)  # type: ignore[attr-defined]
        self._labelled: tuple[object, ...] = ()
        self._background = self._floor

    @property
    def size(self) -> tuple[int, int]:
        """(width, height) of a frame in pixels."""
        width, height = self.fig.canvas.get_width_height()
        return width, height

    @property
    def key_colours(self) -> list[tuple[int, int, int]]:
        """The colours that carry meaning (states, carriers), as 8-bit RGB: a GIF's
        palette keeps them exact however few pixels of the first frame have them."""
        named = [*STATE_COLOURS.values(), _UNKNOWN_STATE, *self._colours.values(), _DYNAMIC_QUEUE]
        return [_rgb8(colour) for colour in named]

    def draw(self, frame: FloorFrame) -> npt.NDArray[np.uint8]:
        """The frame as an (height, width, 3) RGB array."""
        snapshot = frame.snapshot
        on_floor = {at.carrier: at for at in snapshot.carriers}
        for carrier in sorted(on_floor.keys() - self._carriers.keys()):
            self._carrier(carrier)
        for carrier, artists in self._carriers.items():
            at = on_floor.get(carrier)
            if at is None:
                artists.hide()
            else:
                trail = snapshot.trails[carrier]
                artists.show(at, (trail.x, trail.y))
        for station, label in self._stations.items():
            label.set_text(f"{station}\n{snapshot.stations.get(station) or '?'}")
        for point in frame.queue_points:
            self._queue_point(point)
        discs = [self._carriers[c].disc for c in sorted(on_floor)]
        arrange_labels(self.fig, self.ax, discs, self.scene)
        step = f"  step {snapshot.step}" if self._stepped else ""
        self.clock.set_text(f"t = {snapshot.t_ns / 1e9:.1f} s{step}")
        canvas = self.fig.canvas
        canvas.restore_region(self._station_layer())  # type: ignore[attr-defined]
        for artist in sorted(self._moving(), key=lambda a: a.get_zorder()):
            if artist.get_visible():
                self.ax.draw_artist(artist)
        rgba = np.asarray(canvas.buffer_rgba())  # type: ignore[attr-defined]
        return np.ascontiguousarray(rgba[:, :, :3])

    def _station_layer(self) -> object:
        """The floor with the workstation labels as they are now, redrawn only when one
        changed (a new state, or moved off a carrier): text is most of a frame's cost.
        So the labels lie under the carriers, which they are placed to keep clear of."""
        labels = self._stations.values()
        now = tuple(
            (t.get_text(), t.xy, t.xyann, t.get_horizontalalignment(), t.get_verticalalignment())
            for t in labels
        )
        if now != self._labelled:
            canvas = self.fig.canvas
            canvas.restore_region(self._floor)  # type: ignore[attr-defined]
            for label in labels:
                self.ax.draw_artist(label)
            self._background = canvas.copy_from_bbox(self.fig.bbox)  # type: ignore[attr-defined]
            self._labelled = now
        return self._background

    def _moving(self) -> list[Artist]:
        moving: list[Artist] = []
        for artists in self._carriers.values():
            moving += artists.artists()
        for ring, tick in self._queue.values():
            moving += [ring, tick]
        moving.append(self.clock)
        return moving

    def _carrier(self, carrier: str) -> _CarrierArtists:
        if carrier not in self._colours:  # a carrier the run's header did not announce
            self._colours = carrier_colours([*self._colours, carrier])
        artists = _CarrierArtists(self.ax, carrier, self._colours[carrier])
        artists.hide()
        self._carriers[carrier] = artists
        return artists

    def _queue_point(self, point: QueuePointAt) -> None:
        key = (point.workstation, point.slot)
        if key not in self._queue:
            ring = Circle((0.0, 0.0), CARRIER_RADIUS, fill=False, edgecolor=_DYNAMIC_QUEUE,
                          linewidth=1.1, zorder=Z_RUN - 1, animated=True)  # fmt: skip
            self.ax.add_patch(ring)
            tick = _line(self.ax, color=_DYNAMIC_QUEUE, linewidth=1.0, zorder=Z_RUN - 1)
            self._queue[key] = (ring, tick)
        ring, tick = self._queue[key]
        ring.set_center((point.x, point.y))
        tip = (point.x + 0.16 * math.cos(point.theta), point.y + 0.16 * math.sin(point.theta))
        tick.set_data([point.x, tip[0]], [point.y, tip[1]])

    def _legend(self, dynamic_queues: bool) -> list[Artist]:
        keys: list[Artist] = [
            Line2D([], [], color=c, linewidth=2, label=f"{k} trail, plan")
            for k, c in self._colours.items()
        ]
        disc: dict[str, Any] = {"marker": "o", "markersize": 8, "linestyle": "none",
                                "markeredgecolor": "black"}  # fmt: skip
        keys += [
            Line2D([], [], markerfacecolor=STATE_COLOURS[s], label=s, **disc)
            for s in CARRIER_STATES
        ]
        keys.append(Line2D([], [], marker="s", markerfacecolor="none", markeredgecolor="#555555",
                           linestyle="none", label="plan goal"))  # fmt: skip
        keys += legend_keys()
        if dynamic_queues:
            ring: dict[str, Any] = {"marker": "o", "linestyle": "", "markerfacecolor": "none"}
            keys.append(
                Line2D([], [], markeredgecolor=_DYNAMIC_QUEUE, label="queue point now", **ring)
            )
        return keys


def video_title(header: RunStarted | None, name: str, speed: float) -> str:
    """The run's id, strategy, carriers and seed, and how fast the video plays."""
    pace = f"{speed:g}x real time"
    if header is None:
        return f"{name}, {pace}"
    return (
        f"{header.run_id}: strategy {header.strategy}, {header.carriers} carriers, "
        f"seed {header.seed}; {pace}"
    )


def _rgb8(colour: str) -> tuple[int, int, int]:
    red, green, blue = to_rgb(colour)
    return round(255 * red), round(255 * green), round(255 * blue)


def _line(ax: Axes, **style: Any) -> Line2D:
    (line,) = ax.plot([], [], animated=True, **style)
    return line


def _short(carrier: str) -> str:
    """The carrier's number (`polybot03` -> `03`), or its whole id without one."""
    digits = carrier[len(carrier.rstrip("0123456789")) :]
    return digits or carrier
