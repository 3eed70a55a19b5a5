"""The run layer of a floor plot at one instant: carriers, their plans and states.

Labels are placed after the layout is fixed (`arrange_labels`): a
workstation's id and state go in its footprint unless a carrier stands there,
and each carrier's number and state above its disc unless that would cover
another carrier or an earlier label, then below, right or left (carriers in a
queue stand 0.6 m apart, about one label wide).
"""

from __future__ import annotations

import math
from typing import Any

from matplotlib.artist import Artist
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Circle
from matplotlib.text import Annotation

from spice.floor import CARRIER_RADIUS
from spice.report._floor import Z_LABEL, Z_RUN, station_spots
from spice.report._labels import Spot, apply_spot, place_labels, spots_around
from spice.report._runview import CarrierAt, Snapshot
from spice.scenario import Scenario

__all__ = ["arrange_labels", "draw_snapshot", "snapshot_keys"]

_PLAN: dict[str, Any] = {"linestyle": (0, (3, 2)), "linewidth": 1.3}
_GOAL: dict[str, Any] = {
    "marker": "s",
    "markersize": 6,
    "markerfacecolor": "none",
    "markeredgewidth": 1.3,
    "linestyle": "none",
}
_DISC: dict[str, Any] = {"edgecolor": "black", "linewidth": 0.6, "alpha": 0.9}
_LABEL: dict[str, Any] = {
    "fontsize": 6,
    "bbox": {"boxstyle": "round,pad=0.15", "facecolor": "white", "alpha": 0.8, "linewidth": 0},
}
_KEY_GREY = "#555555"


def draw_snapshot(
    ax: Axes,
    snapshot: Snapshot,
    colours: dict[str, str],
    scenario: Scenario,
    *,
    states: bool = True,
) -> list[Circle]:
    """Each carrier's disc, heading, trail, rest of plan and state; each workstation's state.

    Returns the discs, one per carrier on the floor; each disc's gid is its carrier id
    and its label (an `Annotation`) is in `ax.texts` with gid `carrier:<id>`. Without
    `states` a label is the carrier's number alone (the colours say the states).
    """
    discs = []
    for at in snapshot.carriers:
        colour = colours[at.carrier]
        trail = snapshot.trails[at.carrier]
        ax.plot(trail.x, trail.y, color=colour, linewidth=0.9, alpha=0.35, zorder=Z_RUN)
        if at.plan:
            _draw_plan(ax, at.plan, colour)
        discs.append(_draw_carrier(ax, at, colour, states))
    labels = {t.get_gid(): t for t in ax.texts}
    for station in scenario.workstations:
        state = snapshot.stations.get(station.id) or "?"
        labels[station.id].set_text(f"{station.id}\n{state}")
    return discs


def snapshot_keys(colours: dict[str, str]) -> list[Artist]:
    """Legend entries: one disc per carrier, the plan and its goal."""
    disc: dict[str, Any] = {
        "marker": "o",
        "markersize": 8,
        "linestyle": "none",
        "markeredgecolor": "black",
    }
    keys: list[Artist] = [Line2D([], [], color=c, label=k, **disc) for k, c in colours.items()]
    keys.append(Line2D([], [], color=_KEY_GREY, label="plan from now", **_PLAN))
    keys.append(Line2D([], [], markeredgecolor=_KEY_GREY, label="plan goal", **_GOAL))
    return keys


def arrange_labels(fig: Figure, ax: Axes, discs: list[Circle], scenario: Scenario) -> None:
    """Move workstation labels off the carriers, then carrier labels off everything placed."""
    labels = {t.get_gid(): t for t in ax.texts if isinstance(t, Annotation)}
    moves: list[tuple[Annotation, list[Spot]]] = [
        (labels[ws.id], station_spots(ws)) for ws in scenario.workstations
    ]
    for disc in discs:
        x, y = disc.center
        moves.append((labels[f"carrier:{disc.get_gid()}"], spots_around(x, y, CARRIER_RADIUS)))
    place_labels(fig, ax, discs, moves)


def _draw_plan(ax: Axes, plan: tuple[tuple[float, float], ...], colour: str) -> None:
    """The plan as a dashed line through its waypoints (one per STAP step), its goal a square."""
    x, y = zip(*plan, strict=True)
    ax.plot(x, y, color=colour, zorder=Z_RUN + 1, **_PLAN)
    ax.plot(x, y, ".", color=colour, markersize=3.5, zorder=Z_RUN + 1)
    # Above the labels: the goal of an entering carrier lies in the workstation's footprint.
    ax.plot(x[-1], y[-1], markeredgecolor=colour, zorder=Z_LABEL + 1, **_GOAL)


def _draw_carrier(ax: Axes, at: CarrierAt, colour: str, state: bool = True) -> Circle:
    """The carrier's disc with a white tick the way it faces, and a label: number and state."""
    disc = Circle((at.x, at.y), CARRIER_RADIUS, facecolor=colour, zorder=Z_RUN + 2, **_DISC)
    disc.set_gid(at.carrier)
    ax.add_patch(disc)
    tip_x = at.x + CARRIER_RADIUS * math.cos(at.theta)
    tip_y = at.y + CARRIER_RADIUS * math.sin(at.theta)
    ax.plot([at.x, tip_x], [at.y, tip_y], color="white", linewidth=1.6, zorder=Z_RUN + 3)
    label = ax.annotate(
        f"{_short(at.carrier)} {at.state if state else ''}".strip(),
        (at.x, at.y),
        xytext=(0, 0),
        textcoords="offset points",
        zorder=Z_LABEL - 1,
        **_LABEL,
    )
    label.set_gid(f"carrier:{at.carrier}")
    apply_spot(label, spots_around(at.x, at.y, CARRIER_RADIUS)[0])
    return disc


def _short(carrier: str) -> str:
    """The carrier's number (`polybot03` -> `03`): its colour already says which it is."""
    digits = carrier[len(carrier.rstrip("0123456789")) :]
    return digits or carrier
