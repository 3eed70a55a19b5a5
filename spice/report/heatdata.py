"""The numbers of a congestion heat map, read from the SQL views of `views/heat.sql`.

A heat map shows one quantity per 0.25 m floor cell: `occupied` (carrier-seconds in the
cell), `waiting` (carrier-seconds stopped there with a task, not being processed) or
`contacts`. The numbers are always the views' (`heat_cells_over`, `heat_groups_over`),
so `spice plot --heat`, the campaign report and `spice sql` cannot disagree: a single log
is ingested into an in-memory database first, through the same ingest as `spice ingest`.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import duckdb

from spice.analysis.ingest import ingest_into
from spice.errors import LogError, UsageError

__all__ = [
    "QUANTITIES",
    "HeatCells",
    "Quantity",
    "group_title",
    "has_heat_views",
    "heat_of_groups",
    "heat_of_log",
    "quantity",
]


@dataclass(frozen=True)
class Quantity:
    """One quantity a heat map can show: its column in the views, its name and unit."""

    column: str
    label: str
    unit: str
    """Empty for counts, whose label is their unit."""


#: The quantities by the name `spice plot --heat` takes.
QUANTITIES: dict[str, Quantity] = {
    "occupied": Quantity("occupied_s", "time occupied", "carrier-s"),
    "waiting": Quantity("waiting_s", "time waiting", "carrier-s"),
    "contacts": Quantity("contacts", "contacts", ""),
}


def quantity(name: str) -> Quantity:
    """The quantity called `name`; UsageError naming the choices if there is none."""
    found = QUANTITIES.get(name)
    if found is None:
        raise UsageError(
            f"--heat {name!r}: expected one of {', '.join(QUANTITIES)} "
            "(time in the cell, time stopped there with a task, contacts there)."
        )
    return found


@dataclass(frozen=True)
class HeatCells:
    """One panel's numbers: the cells with a value above 0 and where they came from."""

    title: str
    cells: tuple[tuple[int, int, float], ...]
    """(ix, iy, value): the cell spans [ix, ix + 1) x [iy, iy + 1) times `cell_m`."""
    runs: int
    per_run: bool
    """Values are means per run of a group (else one run's)."""
    window_s: float
    """The longest of the panel's runs' windows, seconds."""
    strategy: str | None = None
    carriers: int | None = None
    file: str | None = None
    """A log of the panel's runs, for its scenario (the floor to draw under it)."""


def heat_of_log(log: str | os.PathLike[str], name: str, last_s: float | None) -> HeatCells:
    """One run's cells for quantity `name` over its last `last_s` s (None or 0: the whole
    run), through an in-memory ingest of the log; LogError if the log cannot be read."""
    path = Path(log)
    q = quantity(name)
    con = duckdb.connect(":memory:", config={"autoinstall_known_extensions": False})
    try:
        report = ingest_into(con, [path.resolve()])
        if report.failed:
            raise LogError(f"{path}: {report.failed[0][1]}")
        (run_id,) = con.execute("SELECT run_id FROM runs").fetchone() or ("?",)
        rows = con.execute(
            f"SELECT ix, iy, {q.column} FROM heat_cells_over(?) ORDER BY ix, iy", [last_s]
        ).fetchall()
        cells = tuple((int(ix), int(iy), float(v)) for ix, iy, v in rows if v and v > 0)
        (window_ns,) = con.execute(
            "SELECT max(end_ns - start_ns) FROM run_window(?)", [last_s]
        ).fetchone() or (0,)
        return HeatCells(str(run_id), cells, 1, False, (window_ns or 0) / 1e9, file=str(path))
    finally:
        con.close()


def heat_of_groups(
    con: Any,
    name: str,
    last_s: float | None,
    *,
    strategy: str | None = None,
    carriers: int | None = None,
) -> list[HeatCells]:
    """One panel per strategy and carrier count of the database (those picked, if given),
    in strategy then carrier order; UsageError if the picks match no runs."""
    q = quantity(name)
    picks = [strategy, strategy, carriers, carriers]
    groups = con.execute(
        "SELECT r.strategy, r.carriers, count(*), min(r.file), max(w.end_ns - w.start_ns) "
        f"FROM runs AS r JOIN run_window(?) AS w USING (run_id) {_PICK} "
        "GROUP BY ALL ORDER BY r.strategy NULLS LAST, r.carriers NULLS LAST",
        [last_s, *picks],
    ).fetchall()
    if not groups:
        raise UsageError(_no_runs(con, strategy, carriers))
    # One query for every panel: each heat_groups_over computes the cells of all runs.
    cells: dict[tuple[Any, Any], list[tuple[int, int, float]]] = {}
    for strat, count, ix, iy, value in con.execute(
        f"SELECT r.strategy, r.carriers, ix, iy, {q.column} FROM heat_groups_over(?) AS r "
        f"{_PICK} ORDER BY ix, iy",
        [last_s, *picks],
    ).fetchall():
        if value and value > 0:
            cells.setdefault((strat, count), []).append((int(ix), int(iy), float(value)))
    panels = []
    for strat, count, runs, file, window_ns in groups:
        title = group_title(strat, count, runs)
        found = tuple(cells.get((strat, count), ()))
        window = (window_ns or 0) / 1e9
        panels.append(HeatCells(title, found, runs, True, window, strat, count, file))
    return panels


def group_title(strategy: str | None, carriers: int | None, runs: int) -> str:
    """A panel's title: `stap, 3 carriers (5 runs)`."""
    return f"{strategy}, {carriers} carriers ({runs} run{'s' if runs != 1 else ''})"


_PICK = "WHERE (? IS NULL OR r.strategy = ?) AND (? IS NULL OR r.carriers = ?)"


def _no_runs(con: Any, strategy: str | None, carriers: int | None) -> str:
    """Why no panel was picked, with the groups there are."""
    known = con.execute(
        "SELECT DISTINCT strategy || ' x ' || carriers FROM runs ORDER BY 1"
    ).fetchall()
    picked = " ".join(
        f"{flag} {value}"
        for flag, value in (("--strategy", strategy), ("--carriers", carriers))
        if value is not None
    )
    return (
        f"{picked or 'the database'}: no runs; the database has "
        f"{', '.join(str(k) for (k,) in known) or 'no runs'} (strategy x carriers)."
    )


def has_heat_views(con: Any) -> bool:
    """Whether the database has the heat views (one made by an older SPICE has not,
    until it is ingested into again)."""
    found = con.execute(
        "SELECT count(*) FROM duckdb_functions() WHERE function_name = 'heat_groups_over'"
    ).fetchone()
    return bool(found and found[0])
