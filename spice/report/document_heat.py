"""The report's congestion section: where carriers stood waiting, per strategy and carriers.

The quantity is the time waiting (views/heat.sql: stopped with a task, not being
processed), not the time occupied: occupied time is mostly where carriers must be
whatever the planner does (the processing poses, the queue points, the way between
workstations), so its maps look alike; waiting is what congestion costs, and where it
piles up (at a queue point, at a junction, in front of a gantry) tells the strategies
apart. The numbers go into report.json (`heat`: every cell of every panel, the means
per run of `heat_groups_over` over the report's window) and the figure is drawn from
them, as every other figure of the report is drawn from the JSON.
"""

from __future__ import annotations

from typing import Any

from spice.errors import SpiceError
from spice.report.document_blocks import Block, Figure, Heading, Paragraph
from spice.report.document_data import Dataset
from spice.report.heatdata import (
    QUANTITIES,
    HeatCells,
    group_title,
    has_heat_views,
    heat_of_groups,
)
from spice.report.heatmap import CELL_M, heat_png, plot_heat
from spice.report.heatplot import scenario_of_log
from spice.scenario import Scenario, load_scenario

__all__ = ["QUANTITY", "heat_blocks", "heat_section"]

#: The quantity the report maps (see the module docstring for why).
QUANTITY = "waiting"


def heat_section(con: Any, data: Dataset) -> dict[str, Any]:
    """report.json's `heat`: the quantity, the cell size, the window and one panel per
    strategy and carrier count with its cells `[ix, iy, mean per run]` (those above 0)."""
    q = QUANTITIES[QUANTITY]
    out: dict[str, Any] = {
        "quantity": QUANTITY,
        "column": q.column,
        "label": q.label,
        "unit": f"{q.unit} per run",
        "cell_m": CELL_M,
        "last_s": data.last_s,
        "pooled": [f.name for f in data.factors if f.name not in ("strategy", "carriers")],
        "panels": [],
        "note": None,
    }
    if not has_heat_views(con):
        out["note"] = (
            "The database was made by an older SPICE and has no heat views; "
            "spice ingest on it again adds them (unchanged runs are skipped)."
        )
        return out
    scenario = {r.file: r.scenario for r in data.runs}
    for panel in heat_of_groups(con, QUANTITY, data.last_s):
        out["panels"].append(
            {
                "strategy": panel.strategy,
                "carriers": panel.carriers,
                "runs": panel.runs,
                "window_s": panel.window_s,
                "file": panel.file,
                "scenario": scenario.get(panel.file or ""),
                "cells": [list(c) for c in panel.cells],
            }
        )
    return out


def heat_blocks(report: dict[str, Any], number: int) -> list[Block]:
    """The section: a heading, how to read the figure, the figure (Figure `number`)."""
    heat = report.get("heat")
    if heat is None:  # a report.json of an earlier version
        return []
    out: list[Block] = [Heading("Congestion on the floor", 2)]
    if heat["note"] or not heat["panels"]:
        out.append(Paragraph(heat["note"] or "No run has poses to map.", note=True))
        return out
    window = f"the last {heat['last_s']:g} s" if heat["last_s"] else "the whole"
    pooled = heat["pooled"]
    out.append(
        Paragraph(
            f"Each {heat['cell_m']:g} m floor cell is coloured by the seconds carriers stood "
            "still there (below 0.02 m/s) while they had a task and were not being "
            f"processed, summed over the carriers of a run in {window} of it and averaged "
            "over the runs of each strategy (columns) and carrier count (rows); one colour "
            "scale, logarithmic, for all panels. Dark cells are where carriers queue or block "
            "one another; a strategy whose map has fewer and paler cells loses less time to "
            "congestion. Workstations, their queue points and the start are drawn on top."
            + (f" Runs of every level of {', '.join(pooled)} are pooled." if pooled else "")
        )
    )
    panels = [_panel(p) for p in heat["panels"]]
    scenes = {
        p.file: _floor(p.file, s["scenario"]) for p, s in zip(panels, heat["panels"], strict=True)
    }
    q = QUANTITIES[heat["quantity"]]
    title = f"{q.label} per {heat['cell_m']:g} m cell, mean per run"
    png = heat_png(plot_heat(panels, q, lambda p: scenes[p.file], title))
    caption = f"Figure {number}: {q.label} per floor cell, by strategy and carrier count."
    out.append(Figure(png, caption, wide=True))
    return out


def _panel(p: dict[str, Any]) -> HeatCells:
    runs = p["runs"]
    title = group_title(p["strategy"], p["carriers"], runs)
    cells = tuple((int(ix), int(iy), float(v)) for ix, iy, v in p["cells"])
    return HeatCells(
        title, cells, runs, True, p["window_s"], p["strategy"], p["carriers"], p["file"]
    )


def _floor(file: str | None, name: str | None) -> Scenario | None:
    """The floor of a panel: its log's scenario, else the shipped one of that name, else
    none (the cells are drawn alone): a report is still made when logs have moved."""
    for source in (file, name):
        if source is None:
            continue
        try:
            return scenario_of_log(source) if source == file else load_scenario(source)
        except (SpiceError, OSError):
            continue
    return None
