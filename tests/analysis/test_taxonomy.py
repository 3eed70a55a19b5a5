"""The error taxonomy of report 5.2.2 by its written rules, on hand-made events."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from spice.analysis.taxonomy import (
    CATEGORIES,
    HELD_S,
    MERGE_S,
    applies,
    classify_errors,
    stepped,
)
from spice.cli import main
from spice.events import (
    AgentLost,
    CarrierArrived,
    CarrierCalled,
    Contact,
    Event,
    FaultInjected,
    PlanEmitted,
    PlanFailed,
    Pose,
    RunStarted,
    StateChanged,
)
from spice.floor import workstation_geometry
from spice.kernel.config import RunConfig
from spice.runtime.simulation import simulate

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


def touch(t: int, escape: bool = False, b: str = "b") -> Contact:
    return Contact(
        t_ns=t,
        source="sim",
        a="a",
        b=b,
        relative_speed=0.1,
        a_can_escape=escape,
        b_can_escape=False,
    )


def apart(t: int, gap: float = 0.6) -> list[Event]:
    return [pose(t, "a", 0.0, 0.0), pose(t, "b", gap, 0.0)]


def together(t: int) -> list[Event]:
    return apart(t, 0.44)


def test_a_pair_parting_by_a_hair_and_touching_again_is_one_collision() -> None:
    events: list[Event] = [header(), *together(0), touch(1 * _S)]
    events += [*apart(2 * _S), *together(3 * _S), touch(3 * _S)]  # apart 1 s: the same one
    events += [*apart(4 * _S)]
    assert count(events) == {"small collision": 1}  # they parted by themselves


def test_a_pair_touching_again_after_parting_for_a_while_is_a_second_collision() -> None:
    events: list[Event] = [header(), *together(0), touch(1 * _S), *apart(2 * _S)]
    events += [*apart(2 * _S + round(MERGE_S * _S) + 1), *together(9 * _S), touch(9 * _S)]
    events += [*apart(10 * _S), *apart(13 * _S)]
    assert count(events) == {"small collision": 2}


def test_a_collision_the_operator_ends_is_fatal_and_not_counted_again_as_a_rescue() -> None:
    events: list[Event] = [header(), *together(0), touch(1 * _S, escape=True)]
    events += [lift(21 * _S, "a"), *apart(22 * _S), *apart(30 * _S)]
    assert count(events) == {"fatal collision": 1}


def test_neither_able_to_escape_but_parting_by_themselves_is_small() -> None:
    events: list[Event] = [header(), *together(0), touch(1 * _S), *apart(4 * _S)]
    assert count(events) == {"small collision": 1}


def test_stuck_together_for_the_operators_patience_is_fatal_without_an_operator() -> None:
    held = round(HELD_S * _S)
    events: list[Event] = [header("stap"), *together(0), touch(1 * _S, escape=True)]
    events += [*together(held), *apart(held + 2 * _S)]
    assert count(events) == {"fatal collision": 1}


def test_a_collision_open_at_the_window_end_is_judged_by_its_flags() -> None:
    window = (0, 10 * _S)
    pinned: list[Event] = [header(), *together(0), touch(5 * _S)]
    grazing: list[Event] = [header(), *together(0), touch(5 * _S, escape=True)]
    assert count(pinned, window) == {"fatal collision": 1}
    assert count(grazing, window) == {"small collision": 1}


def test_walls_and_collisions_before_the_window_are_not_counted() -> None:
    events: list[Event] = [header(), *together(0), touch(1 * _S, b="wall"), touch(2 * _S)]
    events += [*apart(3 * _S), *apart(8 * _S)]
    assert count(events, (0, 10 * _S)) == {"small collision": 1}
    assert count(events, (3 * _S, 10 * _S)) == {}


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


def plan(t: int, c: str, planner: str) -> PlanEmitted:
    return PlanEmitted(
        t_ns=t, source="planner", carrier=c, planner=planner, start_step=0, waypoints=()
    )


def test_in_a_simulated_run_the_straight_line_error_is_the_straight_line_plan() -> None:
    called = CarrierCalled(t_ns=1, source="ws", carrier="c", workstation="ws")
    arrived = CarrierArrived(t_ns=9, source="c", carrier="c", workstation="ws", at="processing")
    # Round the corner at the entry, 0.3 m off it, on the planner's way in: no error.
    rounded = [header(), called, plan(2, "c", "fpsp"), pose(3, "c", G.entry.x, G.entry.y + 0.3)]
    skipped = [header(), called, plan(2, "c", "straight"), pose(3, "c", G.entry.x, G.entry.y)]
    replanned = [*skipped[:3], plan(4, "c", "fpsp")]

    def planned(events: list[Event]) -> dict[str, int]:
        result = classify_errors([*events, arrived], (0, 1000 * _S), GANTRIES, planned=True)
        return {k: v for k, v in result.items() if v}

    assert planned(rounded) == {}
    assert count([*rounded, arrived]) == {"straight-line planner": 1}  # the path rule's call
    assert planned(skipped) == {"straight-line planner": 1}
    assert planned(replanned) == {}  # the last plan into the workstation is what it drove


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


def test_a_carrier_lost_is_a_system_error_and_a_link_blip_is_none() -> None:
    """Issue 17 item 10: a carrier the swarm manager lost (and its task with it) counts; a
    link that came back within the timeouts does not (it once counted every reconnect)."""
    down = FaultInjected(t_ns=3 * _S, source="faults", target="c", kind="disconnect")
    up = FaultInjected(t_ns=6 * _S, source="faults", target="c", kind="reconnect")
    lost = AgentLost(t_ns=20 * _S, source="swarm_manager", agent="c", silent_ns=10 * _S)
    station = AgentLost(t_ns=21 * _S, source="swarm_manager", agent="lid_cell", silent_ns=1)
    blip: list[Event] = [header(), pose(1, "c", 1.0, 1.0), down, up]
    assert count(blip) == {}
    assert count([*blip, lost, station]) == {"system error": 1}


def test_spice_metrics_reports_the_categories(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "fpsp.mcap"
    simulate(RunConfig(strategy="fpsp-sq", carriers=3, duration_s=60), path)
    assert main(["metrics", str(path), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert set(out["errors_by_category"]) == set(CATEGORIES)
    assert list(out)[:8] == [
        "tasks_completed",
        "mean_task_time_s",
        "mean_cycle_time_s",
        "mean_occupancy_pct",
        "mean_enqueued_time_s",
        "contacts",
        "errors",
        "tasks_aborted",
    ]


def test_which_categories_apply_to_a_stepped_and_to_a_path_planner() -> None:
    # The '-' cells of the report's tables 5.1-5.3.
    not_stepped = {c for c in CATEGORIES if not applies(c, stepped=True)}
    not_path = {c for c in CATEGORIES if not applies(c, stepped=False)}
    assert not_stepped == {
        "straight-line planner",
        "stuck in workstation",
        "deadlock (no collision)",
        "unable to move",
    }
    assert not_path == {"small collision"}
    with pytest.raises(ValueError, match="not an error category"):
        applies("collision", stepped=True)


def _never_built(site: object) -> Any:
    raise AssertionError("the taxonomy asks a strategy's plan kind, it builds nothing")


def test_stepped_comes_from_the_registry_not_the_name() -> None:
    from spice.kernel import strategies
    from spice.kernel.strategies import Strategy, register, registered

    kinds = {s.name: s.stepped for s in registered()}
    assert all(stepped(name) is kind for name, kind in kinds.items())
    assert any(kinds.values()) and not all(kinds.values())
    assert stepped("unknown") is None  # an imported run's strategy SPICE does not know
    # A strategy of any name is judged by its plan kind.
    path_planner = Strategy(
        name="stap-but-paths", summary="", traffic=_never_built, planners={"straight": "path"}
    )
    register(path_planner)
    try:
        assert stepped("stap-but-paths") is False
    finally:
        del strategies._REGISTERED[path_planner.name]
