"""Floor plots of a run: where the carriers drove, or the floor at one instant.

`plot_run` reads a run log and returns a matplotlib `Figure` (Agg canvas, no
pyplot state): the occupancy map, workstations, static queue points and start
pose (report figure 3.5), and on top either every carrier's trace over a time
span with the contacts, or (`at_s`) each carrier's pose, state and the rest of
its space-time plan (report figure 4.12) with the workstation states.

Traces are thinned for drawing to one point per 2 cm of travel: a carrier
waiting in a queue logs ten identical poses a second, which draw as nothing
but cost time; the line looks the same.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt
from matplotlib.artist import Artist
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.colors import to_hex
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from spice.errors import LogError, UsageError
from spice.events import RunStarted
from spice.kernel.strategies import strategy, strategy_names
from spice.log import LogReader
from spice.report._floor import Z_RUN, draw_map, draw_stations, known_extent, legend_keys
from spice.report._runview import (
    Trace,
    carrier_order,
    read_contacts,
    read_header,
    read_snapshot,
    read_traces,
    resolve_scenario,
)
from spice.report._snapshot import arrange_labels, draw_snapshot, snapshot_keys
from spice.scenario import Scenario
from spice.scene.colours import STATE_COLOURS, UNKNOWN_STATE

__all__ = [
    "FIGSIZE",
    "FORMATS",
    "carrier_colours",
    "draw_snapshot",
    "draw_traces",
    "plot_format",
    "plot_run",
    "save_plot",
]

#: Output formats, chosen by the file's extension.
FORMATS = ("png", "svg", "pdf")
#: Figure size in inches: pixels are these times the dpi.
FIGSIZE = (10.0, 6.0)
_S = 1_000_000_000
_THIN_M = 0.02
_GAP_NS = 2 * _S  # a longer silence in a trace (a carrier off and on) breaks its line
_PALETTE = (
    "#1f77b4",
    "#ff7f0e",
    "#2ca02c",
    "#9467bd",
    "#8c564b",
    "#e377c2",
    "#17becf",
    "#bcbd22",
    "#7f7f7f",
    "#393b79",
)  # tab10 without its red, which marks contacts


def plot_run(
    log_path: str | os.PathLike[str],
    *,
    at_s: float | None = None,
    from_s: float | None = None,
    until_s: float | None = None,
    scenario: str | None = None,
) -> Figure:
    """The floor plot of a run log: traces over [from_s, until_s], or the floor at `at_s`.

    The scenario is the one the log's RunStarted names unless `scenario` (a
    shipped name or a TOML path) is given. Raises UsageError for times outside
    the run and LogError for a log without RunStarted or an unloadable scenario.
    """
    with LogReader(log_path) as log:
        span = log.time_range()
        if span is None:
            raise LogError(f"{log.path}: holds no events, so there is nothing to plot.")
        header = read_header(log)
        scene = resolve_scenario(log, header, scenario)
        start_ns, stop_ns = _window(span[1], at_s, from_s, until_s)
        fig, ax = _figure(scene)
        if at_s is None:
            keys = _traces_layer(ax, log, scene, header, start_ns, stop_ns)
            last = span[1] if until_s is None else round(until_s * _S)
            when = f"{(start_ns or 0) / _S:.1f} s to {last / _S:.1f} s"
        else:
            snapshot = read_snapshot(log, round(at_s * _S), {ws.id for ws in scene.workstations})
            seen = {c.carrier for c in snapshot.carriers}
            if len(seen) > MANY:  # a fleet: coloured by state, the legend the states
                colours = {
                    c.carrier: STATE_COLOURS.get(c.state, UNKNOWN_STATE) for c in snapshot.carriers
                }
                discs = draw_snapshot(ax, snapshot, colours, scene, states=False)
                keys = _state_keys({c.state for c in snapshot.carriers})
            else:
                colours = carrier_colours(carrier_order(scene, header, seen))
                discs = draw_snapshot(ax, snapshot, colours, scene)
                keys = snapshot_keys(colours)
            keys += _dynamic_queue_points(ax, log, round(at_s * _S))
            stepped = header is not None and _stepped(header.strategy)
            when = f"t = {at_s:.1f} s" + (f" (STAP step {snapshot.step})" if stepped else "")
        ax.set_title(_title(header, log.path, when), fontsize=9, loc="left")
        _legend(ax, keys)
        if at_s is not None:
            arrange_labels(fig, ax, discs, scene)
    return fig


def _traces_layer(
    ax: Axes,
    log: LogReader,
    scene: Scenario,
    header: RunStarted | None,
    start_ns: int | None,
    stop_ns: int | None,
) -> list[Artist]:
    """Draw the traces and contacts within the span; return their legend keys."""
    traces = read_traces(log, start_ns, stop_ns)
    colours = carrier_colours(carrier_order(scene, header, set(traces)))
    draw_traces(ax, traces, colours)
    contacts = read_contacts(log, traces, start_ns, stop_ns)
    _draw_contacts(ax, contacts)
    keys: list[Artist] = [Line2D([], [], color=c, linewidth=2, label=k) for k, c in colours.items()]
    if len(keys) > MANY:  # a fleet's ids would run off the figure: one key for them all
        keys = [Line2D([], [], color="#777777", linewidth=2, label=f"{len(keys)} carriers' traces")]
    keys.append(Line2D([], [], label=f"contact ({len(contacts)})", **_CONTACT_MARK))
    return keys


def _state_keys(states: set[str]) -> list[Artist]:
    """One disc per carrier state on the floor, in the states' order of report 3.3.1."""
    disc: dict[str, Any] = {"marker": "o", "markersize": 8, "linestyle": "none"}
    return [
        Line2D([], [], color=colour, markeredgecolor="black", label=state, **disc)
        for state, colour in STATE_COLOURS.items()
        if state in states
    ]


#: Above this many carriers a plot names states, not carriers: 100 ids fill no legend.
MANY = 20


def _stepped(name: str) -> bool:
    """Whether the run's strategy executes its plans in synchronised steps (STAP)."""
    return name in strategy_names() and strategy(name).stepped


def save_plot(fig: Figure, out: str | os.PathLike[str], dpi: float) -> Path:
    """Write the figure in the format its extension names (png, svg or pdf)."""
    path = Path(out)
    fmt = plot_format(path)
    try:
        fig.savefig(path, format=fmt, dpi=dpi, metadata=_metadata(fmt))
    except OSError as err:
        raise UsageError(f"-o {path}: cannot write the figure ({err.strerror or err}).") from err
    return path


def plot_format(path: Path) -> str:
    """The output format of `path` from its extension; UsageError if it is none of FORMATS."""
    fmt = path.suffix.lower().lstrip(".")
    if fmt not in FORMATS:
        raise UsageError(
            f"-o {path}: cannot tell the format from {path.suffix or 'no extension'!r}; "
            f"end the name in one of {', '.join('.' + f for f in FORMATS)}."
        )
    return fmt


def carrier_colours(carriers: Sequence[str]) -> dict[str, str]:
    """One colour per carrier, by position in `carriers` (repeating after ten)."""
    return {c: to_hex(_PALETTE[i % len(_PALETTE)]) for i, c in enumerate(carriers)}


def draw_traces(ax: Axes, traces: dict[str, Trace], colours: dict[str, str]) -> list[Line2D]:
    """One line per carrier along its (thinned) poses, with a dot where it ended.

    Each line's label and gid is the carrier id, so legends and tests find it.
    """
    lines = []
    for carrier in sorted(traces, key=list(colours).index):
        x, y = _thinned(traces[carrier])
        colour = colours[carrier]
        (line,) = ax.plot(x, y, color=colour, linewidth=1.1, alpha=0.8, zorder=Z_RUN)
        line.set_label(carrier)
        line.set_gid(carrier)
        ax.plot(x[-1:], y[-1:], "o", color=colour, markersize=3.5, zorder=Z_RUN + 1)  # the end
        lines.append(line)
    return lines


_CONTACT_MARK: dict[str, Any] = {
    "marker": "x",
    "color": "#d62728",
    "markersize": 7,
    "markeredgewidth": 1.8,
    "linestyle": "none",
}


def _window(
    end_ns: int, at_s: float | None, from_s: float | None, until_s: float | None
) -> tuple[int | None, int | None]:
    """The [start, stop) of the events to read, after checking the times against the run."""
    end_s = end_ns / _S
    if at_s is not None:
        if from_s is not None or until_s is not None:
            raise UsageError("--at draws one instant; leave out --from and --until with it.")
        if not 0 <= at_s <= end_s:  # also refuses NaN
            raise UsageError(f"--at {at_s:g}: the run lasts 0 to {end_s:.1f} s; pick a time in it.")
        return None, None
    for flag, value in (("--from", from_s), ("--until", until_s)):
        if value is not None and not 0 <= value <= end_s:
            raise UsageError(
                f"{flag} {value:g}: the run lasts 0 to {end_s:.1f} s; pick a time in it."
            )
    if from_s is not None and until_s is not None and not from_s < until_s:
        raise UsageError(f"--from {from_s:g} --until {until_s:g}: the span is empty.")
    start = None if from_s is None else round(from_s * _S)
    stop = None if until_s is None else round(until_s * _S) + 1  # --until is inclusive
    return start, stop


def _figure(scenario: Scenario, figsize: tuple[float, float] = FIGSIZE) -> tuple[Figure, Axes]:
    """A figure with the static floor: map, workstations, queue points, start; axes fitted."""
    fig = Figure(figsize=figsize, layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    omap = scenario.floor_map()
    draw_map(ax, omap)
    draw_stations(ax, scenario)
    x0, x1, y0, y1 = known_extent(omap)
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]", fontsize=8)
    ax.set_ylabel("y [m]", fontsize=8)
    ax.tick_params(labelsize=7)
    return fig, ax


def _thinned(trace: Trace) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    """The trace with one point per `_THIN_M` of travel, NaN-broken at silences."""
    x, y = trace.x, trace.y
    travelled = np.concatenate(([0.0], np.cumsum(np.hypot(np.diff(x), np.diff(y)))))
    keep = np.concatenate(([True], np.diff(np.floor(travelled / _THIN_M)) > 0))
    gap = np.concatenate(([False], np.diff(trace.t_ns) > _GAP_NS))
    keep |= gap | np.roll(gap, -1)  # keep both ends of a silence
    keep[-1] = True
    index = np.flatnonzero(keep)
    xs, ys = x[index], y[index]
    breaks = np.flatnonzero(gap[index])
    return np.insert(xs, breaks, np.nan), np.insert(ys, breaks, np.nan)


def _draw_contacts(ax: Axes, spots: list[tuple[float, float]]) -> None:
    if spots:
        x, y = zip(*spots, strict=True)
        ax.plot(x, y, zorder=Z_RUN + 2, **_CONTACT_MARK)


def _legend(ax: Axes, keys: list[Artist]) -> None:
    """The run layer's keys, then the floor's symbols; outside the axes, on the right."""
    keys = [*keys, *legend_keys()]
    ax.legend(handles=keys, loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7, frameon=False)


def _title(header: RunStarted | None, path: Path, when: str) -> str:
    if header is None:
        return f"{path.name}\n{when}"
    return (
        f"{header.run_id}: strategy {header.strategy}, {header.carriers} carriers, "
        f"seed {header.seed}\n{when}"
    )


def _metadata(fmt: str) -> dict[str, str | None]:
    # Without a date the same run gives the same bytes (PDF and SVG embed one otherwise).
    if fmt == "pdf":
        return {"CreationDate": None, "Producer": "spice"}
    if fmt == "svg":
        return {"Date": None}
    return {"Software": "spice"}


def _dynamic_queue_points(ax: Axes, log: LogReader, at_ns: int) -> list[Artist]:
    """Where the dynamic queue points were at `at_ns` (fpsp-dq), as solid rings; their key."""
    from matplotlib.patches import Circle

    from spice.events import QueueMoved

    where: dict[tuple[str, int], QueueMoved] = {}
    for event in log.events(["/production/queue_moved"], end_ns=at_ns + 1):
        if isinstance(event, QueueMoved):
            where[(event.workstation, event.slot)] = event
    if not where:
        return []
    colour = "#1f5fa8"
    for point in where.values():
        ring = Circle((point.x, point.y), 0.22, fill=False, edgecolor=colour, linewidth=1.1)
        ax.add_patch(ring)
        ax.plot(
            [point.x, point.x + 0.16 * np.cos(point.theta)],
            [point.y, point.y + 0.16 * np.sin(point.theta)],
            color=colour,
            linewidth=1.0,
        )
    key = Line2D([], [], marker="o", linestyle="", markerfacecolor="none", markeredgecolor=colour)
    key.set_label("queue point now (dynamic)")
    return [key]
