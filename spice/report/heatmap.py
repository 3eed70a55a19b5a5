"""Congestion heat maps: the floor with each 0.25 m cell coloured by one quantity.

`plot_heat` draws one panel per `HeatCells` (a run, or a strategy and carrier count of a
campaign: columns are strategies, rows carrier counts), each on its floor map with the
workstations, queue points and start drawn over the cells, and one colour bar for all
panels, so panels compare by colour. Times are on a log scale: a carrier passing through
a cell leaves a tenth of a second there and one held at a queue point minutes, and both
should show; the scale spans three decades below the hottest cell (anything less is
drawn in the palest colour). Contacts, a few per cell, are on a linear scale from 0.
Cells without any value are left out, so the floor shows through.
"""

from __future__ import annotations

import io
import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from matplotlib import colormaps
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.cm import ScalarMappable
from matplotlib.colors import ListedColormap, LogNorm, Normalize
from matplotlib.figure import Figure

from spice.report._floor import Z_MAP, draw_map, draw_stations, known_extent
from spice.report.heatdata import HeatCells, Quantity
from spice.scenario import Scenario

__all__ = ["CELL_M", "heat_png", "plot_heat"]

#: The side of a cell (`heat_cell_m()` in views/heat.sql).
CELL_M = 0.25
# YlOrRd without its palest fifth, which vanishes on the light floor.
_CMAP = ListedColormap(colormaps["YlOrRd"](np.linspace(0.2, 1.0, 256)), "heat")
_DECADES = 3
_PANEL_W = 4.4  # inches per panel of a grid
_ALONE_W = 7.5  # inches of a figure's only panel
# Margins around the panels, inches: tick labels and axis label on the left and at the
# bottom, the title and a panel title on top, the colour bar and its label on the right.
_LEFT, _BOTTOM, _TOP, _RIGHT = 0.5, 0.45, 0.6, 1.05


def plot_heat(
    panels: Sequence[HeatCells],
    q: Quantity,
    floor: Callable[[HeatCells], Scenario | None],
    title: str,
) -> Figure:
    """The heat map figure: one panel per entry of `panels`, `floor(panel)` under each
    (None: the cells alone), a shared colour bar in `q`'s unit, `title` on top."""
    columns = list(dict.fromkeys(p.strategy for p in panels))
    rows = list(dict.fromkeys(p.carriers for p in panels))
    if len(columns) * len(rows) < len(panels):  # not a strategy x carriers grid
        columns, rows = [p.strategy for p in panels], [None]
    scenes = [floor(p) for p in panels]
    extents = [_extent(p, s) for p, s in zip(panels, scenes, strict=True)]
    # One floor under every panel: shared axes label only the outer ones.
    share = len(set(extents)) == 1 and len(panels) == len(rows) * len(columns)
    fig, grid = _grid(len(rows), len(columns), extents, share, len(panels) == 1)
    norm = _norm(panels, q)
    used: list[Axes] = []
    for panel, scene, extent in zip(panels, scenes, extents, strict=True):
        r = rows.index(panel.carriers) if rows != [None] else 0
        c = columns.index(panel.strategy) if rows != [None] else len(used)
        ax = grid[r][c]
        _panel(ax, panel, scene, extent, norm)
        if not share or r == len(rows) - 1:
            ax.set_xlabel("x [m]", fontsize=7)
        if not share or c == 0:
            ax.set_ylabel("y [m]", fontsize=7)
        used.append(ax)
    for ax in grid.flat:
        if ax not in used:
            ax.set_visible(False)
    bar = fig.colorbar(ScalarMappable(norm, _CMAP), cax=fig.add_axes(_bar_box(fig)))
    per_run = " per run" if any(p.per_run for p in panels) else ""
    unit = f" [{q.unit}{per_run}]" if q.unit else per_run
    bar.set_label(q.label + unit, fontsize=8)
    bar.ax.tick_params(labelsize=7)
    fig.suptitle(
        title, fontsize=9, x=0.01, y=1 - 0.08 / fig.get_size_inches()[1], ha="left", va="top"
    )
    return fig


def _grid(
    nrows: int,
    ncols: int,
    extents: list[tuple[float, float, float, float]],
    share: bool,
    alone: bool,
) -> tuple[Figure, Any]:
    """The figure and its panels, laid out in inches: panels as wide as `_PANEL_W` (or
    `_ALONE_W`) and as tall as the floor's aspect makes them, room for titles, tick
    labels and the colour bar around them. Fixed margins rather than matplotlib's
    constrained layout, which drew the figure twice and took most of its time."""
    width = max(e[1] - e[0] for e in extents)
    height = max(e[3] - e[2] for e in extents)
    panel_w = _ALONE_W if alone else _PANEL_W
    panel_h = panel_w * height / width
    gap_w, gap_h = (0.25, 0.35) if share else (0.65, 0.65)
    fig_w = _LEFT + ncols * panel_w + (ncols - 1) * gap_w + _RIGHT
    fig_h = _TOP + nrows * panel_h + (nrows - 1) * gap_h + _BOTTOM
    fig = Figure(figsize=(fig_w, fig_h))
    FigureCanvasAgg(fig)
    grid = fig.subplots(
        nrows,
        ncols,
        squeeze=False,
        sharex=share,
        sharey=share,
        gridspec_kw={
            "left": _LEFT / fig_w,
            "right": 1 - _RIGHT / fig_w,
            "bottom": _BOTTOM / fig_h,
            "top": 1 - _TOP / fig_h,
            "wspace": gap_w / panel_w,
            "hspace": gap_h / panel_h,
        },
    )
    return fig, grid


def _bar_box(fig: Figure) -> tuple[float, float, float, float]:
    """Where the colour bar goes: right of the panels, most of their height."""
    fig_w, fig_h = fig.get_size_inches()
    bottom, top = _BOTTOM / fig_h, 1 - _TOP / fig_h
    return (1 - (_RIGHT - 0.15) / fig_w, bottom, 0.18 / fig_w, top - bottom)


def heat_png(fig: Figure, dpi: float = 110.0) -> bytes:
    """The figure as PNG bytes without a date or version, so the same numbers give the
    same bytes."""
    out = io.BytesIO()
    fig.savefig(out, format="png", dpi=dpi, metadata={"Software": None})
    return out.getvalue()


def _panel(
    ax: Axes,
    panel: HeatCells,
    scene: Scenario | None,
    extent: tuple[float, float, float, float],
    norm: Normalize,
) -> None:
    if scene is not None:
        draw_map(ax, scene.floor_map())
    if panel.cells:
        ix = np.array([c[0] for c in panel.cells])
        iy = np.array([c[1] for c in panel.cells])
        values = np.full((iy.max() - iy.min() + 1, ix.max() - ix.min() + 1), np.nan)
        values[iy - iy.min(), ix - ix.min()] = [c[2] for c in panel.cells]
        xs = np.arange(ix.min(), ix.max() + 2) * CELL_M
        ys = np.arange(iy.min(), iy.max() + 2) * CELL_M
        ax.pcolormesh(
            xs,
            ys,
            np.ma.masked_invalid(values),
            cmap=_CMAP,
            norm=norm,
            alpha=0.9,
            zorder=Z_MAP + 1,
            rasterized=True,
        )
    if scene is not None:
        draw_stations(ax, scene)
    ax.set_xlim(extent[0], extent[1])
    ax.set_ylim(extent[2], extent[3])
    ax.set_aspect("equal")
    ax.set_title(panel.title, fontsize=8.5, loc="left")
    ax.tick_params(labelsize=6.5)


def _extent(panel: HeatCells, scene: Scenario | None) -> tuple[float, float, float, float]:
    """The axis limits: the map's known part, else the cells' bounds (or a unit square)."""
    if scene is not None:
        return known_extent(scene.floor_map())
    if not panel.cells:
        return (0.0, 1.0, 0.0, 1.0)
    ix = [c[0] for c in panel.cells]
    iy = [c[1] for c in panel.cells]
    return (
        min(ix) * CELL_M - CELL_M,
        (max(ix) + 2) * CELL_M,
        min(iy) * CELL_M - CELL_M,
        (max(iy) + 2) * CELL_M,
    )


def _norm(panels: Sequence[HeatCells], q: Quantity) -> Normalize:
    """One scale for every panel: log over three decades for times, linear for counts."""
    top = max((v for p in panels for _, _, v in p.cells), default=0.0)
    if q.column == "contacts":
        return Normalize(0.0, max(top, 1.0))
    if top <= 0:
        return LogNorm(0.1, 1.0, clip=True)
    # A round top, so the bar's ticks land on powers of ten.
    high = 10 ** math.ceil(math.log10(top))
    return LogNorm(high / 10**_DECADES, high, clip=True)
