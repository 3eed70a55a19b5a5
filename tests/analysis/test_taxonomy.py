"""The error taxonomy of report 5.2.2 by its written rules, on hand-made events."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from spice.analysis.taxonomy import CATEGORIES, classify_errors
from spice.cli import main
from spice.events import (
    CarrierArrived,
    CarrierCalled,
    Contact,
    Event,
    FaultInjected,
    PlanFailed,
    Pose,
    RunStarted,
    StateChanged,
)
from spice.floor import workstation_geometry
from spice.runtime.simulation import RunConfig, simulate

_S = 1_000_000_000
G = workstation_geometry(2.5, 2.5, 0.0)
GANTRIES = {"ws": (G.entry, np.asarray(G.footprint))}


def header(strategy: str = "fpsp-sq") -> RunStarted:
    return RunStarted(
        t_ns=0,
        source="runtime",
        run_id="r",
        scenario="lab",
        floor="lab",
        strategy=strategy,
        queues="static",
        allocator="nearest",
        carriers=2,
        seed=1,
        duration_ns=600 * _S,
        config="{}",
    )


def pose(t: int, c: str, x: float, y: float) -> Pose:
    return Pose(t_ns=t, source="sim", carrier=c, x=x, y=y, theta=0.0)


def lift(t: int, c: str) -> FaultInjected:
    return FaultInjected(t_ns=t, source="operator", target=c, kind="moved_clear")


def count(events: list[Event], window: tuple[int, int] = (0, 1000 * _S)) -> dict[str, int]:
    result = classify_errors(events, window, GANTRIES)
    assert set(result) == set(CATEGORIES)
    return {k: v for k, v in result.items() if v}


def test_collisions_are_fatal_when_neither_can_move_away() -> None:
    events: list[Event] = [header(), pose(1, "a", 0.0, 0.0), pose(1, "b", 0.44, 0.0)]
    events.append(
        Contact(
            t_ns=2,
            source="sim",
            a="a",
            b="b",
            relative_speed=0.1,
            a_can_escape=False,
            b_can_escape=False,
        )
    )
    events.append(
        Contact(
            t_ns=3,
            source="sim",
            a="a",
            b="b",
            relative_speed=0.1,
            a_can_escape=True,
            b_can_escape=False,
        )
    )
    events.append(
        Contact(
            t_ns=4,
            source="sim",
            a="a",
            b="wall",
            relative_speed=0.1,
            a_can_escape=True,
            b_can_escape=False,
        )
    )
    assert count(events) == {"fatal collision": 1, "small collision": 1}


def test_rescues_are_classified_by_where_the_carrier_was() -> None:
    events: list[Event] = [header()]
    events += [pose(1, "near_gantry", 1.75, 2.5), lift(2, "near_gantry")]
    events += [
        pose(3, "w", 5.0, 5.0),
        PlanFailed(t_ns=3, source="fpsp", carrier="w", planner="fpsp", reason="wait"),
        lift(4, "w"),
    ]
    events += [pose(5, "lonely", 8.0, 1.0), lift(6, "lonely")]
    assert count(events) == {
        "stuck in workstation": 1,
        "deadlock (no collision)": 1,
        "unable to move": 1,
    }


def test_the_straight_line_error_is_an_arrival_that_skipped_the_entry() -> None:
    called = CarrierCalled(t_ns=1, source="ws", carrier="c", workstation="ws")
    arrived = CarrierArrived(t_ns=9, source="c", carrier="c", workstation="ws", at="processing")
    via_entry = [header(), called, pose(2, "c", G.entry.x, G.entry.y), arrived]
    cut_in = [header(), called, pose(2, "c", 2.5, 1.9), arrived]
    assert count(via_entry) == {}
    assert count(cut_in) == {"straight-line planner": 1}
    assert count([header("stap"), *cut_in[1:]]) == {}  # STAP's lanes are cells, not poses


def test_a_workstation_the_scenario_does_not_know_is_not_judged() -> None:
    """An imported run may name cells the lab lacks: no entry to pass, so no straight-line error."""
    called = CarrierCalled(t_ns=1, source="x", carrier="c", workstation="paint_cell")
    arrived = CarrierArrived(
        t_ns=9, source="c", carrier="c", workstation="paint_cell", at="processing"
    )
    assert count([header(), called, pose(2, "c", 4.5, 4.5), arrived, lift(12, "c")]) == {
        "unable to move": 1
    }


def test_errors_outside_the_window_do_not_count() -> None:
    events: list[Event] = [
        header(),
        StateChanged(t_ns=5 * _S, source="c", old="ENQUEUED", new="ERROR"),
    ]
    assert count(events, (0, 10 * _S)) == {"system error": 1}
    assert count(events, (6 * _S, 10 * _S)) == {}


def test_spice_metrics_reports_the_categories(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "fpsp.mcap"
    simulate(RunConfig(strategy="fpsp-sq", carriers=3, duration_s=60), path)
    assert main(["metrics", str(path), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert set(out["errors_by_category"]) == set(CATEGORIES)
    assert list(out)[:7] == [
        "tasks_completed",
        "mean_task_time_s",
        "mean_cycle_time_s",
        "mean_occupancy_pct",
        "mean_enqueued_time_s",
        "contacts",
        "errors",
    ]
