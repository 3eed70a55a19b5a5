"""`spice plot --heat`: a heat map of a run log or of a runs database, and the floor under it.

A log is one panel; a database (`.duckdb`, as `spice ingest` and `spice campaign` make
it) one panel per strategy and carrier count, or the one `strategy`/`carriers` pick.
Each panel's floor is the scenario of one of its runs, read from that run's log (which
carries a copy of its scenario), or `scenario` when given.
"""

from __future__ import annotations

import os
from pathlib import Path

from matplotlib.figure import Figure

from spice.analysis.database import DatabaseError, connect_for_queries
from spice.errors import LogError, UsageError
from spice.log import LogReader
from spice.report._runview import read_header, resolve_scenario
from spice.report.heatdata import (
    HeatCells,
    has_heat_views,
    heat_of_groups,
    heat_of_log,
    quantity,
)
from spice.report.heatmap import CELL_M, plot_heat
from spice.scenario import Scenario, load_scenario

__all__ = ["is_database", "plot_heat_source", "scenario_of_log"]


def is_database(path: str | os.PathLike[str]) -> bool:
    """Whether `path` names a runs database (by its `.duckdb` extension) rather than a log."""
    return Path(path).suffix.lower() == ".duckdb"


def plot_heat_source(
    source: str | os.PathLike[str],
    name: str,
    *,
    last_s: float | None = 600.0,
    strategy: str | None = None,
    carriers: int | None = None,
    scenario: str | None = None,
) -> Figure:
    """The heat map of quantity `name` for a log or a database over each run's last
    `last_s` seconds (None: whole runs). UsageError for a bad quantity or a pick that
    matches no runs, LogError or DatabaseError for a source that cannot be read."""
    q = quantity(name)  # a bad name fails before anything is read
    path = Path(source)
    if not is_database(path):
        if strategy is not None or carriers is not None:
            raise UsageError(
                "--strategy and --carriers pick panels of a database; a log is one run."
            )
        panels = [heat_of_log(path, name, last_s)]
    else:
        con = connect_for_queries(path)
        try:
            if not has_heat_views(con):
                raise DatabaseError(
                    f"{path}: has no heat views (made by an older SPICE); add them with "
                    f"`spice ingest RUNS --db {path}` (unchanged runs are skipped)"
                )
            panels = heat_of_groups(con, name, last_s, strategy=strategy, carriers=carriers)
        finally:
            con.close()
    given = None if scenario is None else load_scenario(scenario)

    def floor(panel: HeatCells) -> Scenario | None:
        if given is not None:
            return given
        if panel.file is None or not Path(panel.file).is_file():
            raise LogError(
                f"{panel.file or path}: the log of {panel.title} is not there to name its "
                "scenario; give it with --scenario NAME_OR_PATH."
            )
        return scenario_of_log(panel.file)

    each = "each run" if is_database(path) else "the run"
    window = f"the last {last_s:g} s of {each}" if last_s else f"the whole of {each}"
    longest = max(p.window_s for p in panels)
    title = f"{path.name}: {q.label} per {CELL_M:g} m cell, {window} (up to {longest:.0f} s)"
    return plot_heat(panels, q, floor, title)


def scenario_of_log(file: str | os.PathLike[str]) -> Scenario:
    """The scenario a log's RunStarted names (a copy the log carries, or a shipped one)."""
    with LogReader(file) as log:
        return resolve_scenario(log, read_header(log), None)
