"""Each mechanism of the lab profile, alone: what it changes, and that it is a pure draw."""

from __future__ import annotations

import itertools
import math
import statistics
from pathlib import Path

import pytest

from spice.events import (
    CarrierJoined,
    FaultInjected,
    GoalSet,
    PlanEmitted,
    Pose,
    ProcessingStarted,
    Registered,
    StateChanged,
    TaskAssigned,
)
from spice.fleets.operator import STUCK_NS, Operator
from spice.floor import Pose2D
from spice.kernel.config import RunConfig
from spice.production.workstation import StationSpec, Workstations
from spice.profiles import Localisation
from spice.runtime.assemble import assemble, scenario_of
from spice.sim.localisation import Localiser
from spice.swarm import TaskAllocator
from tests.harness import Harness

_S = 1_000_000_000
_P = 100_000_000


def _localiser(**params: float) -> Localiser:
    return Localiser(7, ("c1", "c2"), Localisation(**params), _P)


def test_the_localisation_error_is_a_pure_function_of_the_carrier_and_the_time() -> None:
    a, b = (
        _localiser(drift_m=0.05, jumps_per_min=2.0, jump_m=0.2),
        _localiser(drift_m=0.05, jumps_per_min=2.0, jump_m=0.2),
    )
    times = [k * _P for k in range(0, 6000, 7)]
    seen = [a.offset("c1", t) for t in times]
    assert seen == [b.offset("c1", t) for t in reversed(times)][::-1]  # any order, same values
    assert seen != [a.offset("c2", t) for t in times]
    assert _localiser().offset("c1", 5 * _S) == (0.0, 0.0)


def test_the_drift_has_its_deviation_and_wanders_slowly() -> None:
    drift = _localiser(drift_m=0.05, drift_s=5.0)
    xs = [drift.offset("c1", k * _P)[0] for k in range(100_000)]
    assert 0.035 < statistics.pstdev(xs) < 0.065  # linear between N(0, 0.05) knots
    steps = [abs(b - a) for a, b in itertools.pairwise(xs)]
    assert max(steps) < 0.05 * 6 / 50  # a 0.1 s step moves it a fiftieth of a knot's way


def test_jumps_come_at_their_rate_and_have_their_size() -> None:
    jumps = _localiser(jumps_per_min=3.0, jump_m=0.2, jump_s=1.0)
    windows = [jumps.offset("c1", k * _S) for k in range(6000)]  # 100 minutes, one per second
    jumped = [w for w in windows if w != (0.0, 0.0)]
    assert 200 < len(jumped) < 400  # 3 a minute
    assert all(math.hypot(dx, dy) == pytest.approx(0.2) for dx, dy in jumped)


def test_the_fourth_variant_ends_after_its_third_step_with_the_defect() -> None:
    def fourth(early: bool) -> TaskAssigned:
        allocator = TaskAllocator(fourth_ends_early=early)
        h = Harness([allocator])
        h.emit(Registered(t_ns=0, source="swarm_manager", agent="c1", kind="carrier"))
        h.emit(StateChanged(t_ns=0, source="c1", old="STARTUP", new="READY_FOR_TASK"))
        allocator.next_task = 3
        h.run_until(1)
        (task,) = h.of(TaskAssigned)
        assert isinstance(task, TaskAssigned)
        return task

    assert fourth(False).stages[-1] == ("back_cover",) and len(fourth(False).stages) == 3
    assert fourth(True).stages == fourth(False).stages[:-1]
    assert fourth(True).variant == fourth(False).variant


def test_processing_lasts_its_time_within_the_jitter_and_the_same_each_time() -> None:
    spec = StationSpec("ws", "lid", 5 * _S, (Pose2D(0, 0, 0),))

    def done_after(seed: int, at_ns: int) -> int:
        stations = Workstations([spec], jitter_ns=_S, seed=seed)
        stations._processing(  # the applier alone: what the fold does with the event
            ProcessingStarted(t_ns=at_ns, source="ws", workstation="ws", carrier="c1", step="lid")
        )
        done = stations.stations["ws"].done_at_ns
        assert done is not None
        return done - at_ns

    took = [done_after(1, k * 7 * _S) for k in range(200)]
    assert all(4 * _S <= t <= 6 * _S for t in took) and len(set(took)) > 150
    assert took == [done_after(1, k * 7 * _S) for k in range(200)]
    assert took != [done_after(2, k * 7 * _S) for k in range(200)]


def _stuck(delay_ns: int) -> int:
    """When a carrier stuck from t=1 is lifted clear, with the tester `delay_ns` later."""
    operator = Operator(
        ("c1",), Pose2D(5.0, 5.0), 600 * _S, rescue=((1.0, 1.0),), rescue_delay_ns=delay_ns
    )
    h = Harness([operator])
    h.run_until(1)
    h.emit(GoalSet(t_ns=1, source="c1", carrier="c1", x=4.0, y=4.0, theta=0.0, purpose="queue"))
    h.emit(Pose(t_ns=1, source="sim", carrier="c1", x=3.0, y=3.0, theta=0.0))
    h.run_until(STUCK_NS + delay_ns + 2 * _S)
    (lift,) = h.of(FaultInjected)
    return lift.t_ns


def test_the_tester_lifts_a_stuck_carrier_after_noticing_walking_and_lifting() -> None:
    assert _stuck(0) == STUCK_NS + _P  # the first period at which it has been stuck 20 s
    assert _stuck(15 * _S) == STUCK_NS + 15 * _S + _P


def test_each_carrier_is_switched_on_a_drawn_while_after_the_one_before() -> None:
    operator = Operator(("c1", "c2", "c3"), Pose2D(5.0, 5.0), 600 * _S, join_delay_ns=10 * _S)
    h = Harness([operator])
    for t in range(0, 60 * _S, _P):
        for joined in h.run_until(t + _P):
            if isinstance(joined, CarrierJoined):  # registered and off the start at once
                h.emit(
                    StateChanged(t_ns=t, source=joined.carrier, old="STARTUP", new="READY_FOR_TASK")
                )
                h.emit(Pose(t_ns=t, source="sim", carrier=joined.carrier, x=0.0, y=0.0, theta=0))
    times = [e.t_ns for e in h.of(CarrierJoined)]
    gaps = [b - a for a, b in zip([0, *times], times, strict=False)]
    assert len(times) == 3 and all(g >= d for g, d in zip(gaps, operator.join_delays, strict=True))
    assert len(set(operator.join_delays)) == 3 and max(operator.join_delays) <= 10 * _S


def test_robots_differ_in_speed_and_turn_by_the_spread() -> None:
    def gains(profile: str, seed: int = 1) -> dict[str, tuple[float, float]]:
        plant = assemble(RunConfig(carriers=5, profile=profile, seed=seed)).plant
        found: dict[str, tuple[float, float]] = plant.drives.gains  # type: ignore[attr-defined]
        return found

    assert gains("ideal") == {}
    lab = gains("lab")
    assert len(lab) == 5 and len(set(lab.values())) == 5 and lab == gains("lab")
    assert all(0.5 <= g <= 1.5 for pair in lab.values() for g in pair) and lab != gains("lab", 2)


def test_the_path_planners_stand_on_the_original_layout_with_the_defect() -> None:
    stap = scenario_of(RunConfig(strategy="stap", profile="lab"))
    fpsp = scenario_of(RunConfig(strategy="fpsp-sq", profile="lab"))
    ideal = scenario_of(RunConfig(strategy="fpsp-sq"))
    assert stap.workstations == ideal.workstations
    moved = {w.id for w in fpsp.workstations} - {
        w.id for w in fpsp.workstations if w in ideal.workstations
    }
    assert moved == {"fuses_cell", "drill_cell"}
    assert all(math.isclose(fpsp.workstation(w).heading, math.pi / 2) for w in moved)


def test_with_the_defect_every_call_in_drives_the_straight_line() -> None:
    config = RunConfig(strategy="fpsp-sq", carriers=2, duration_s=60.0, seed=3)
    system = assemble(config)
    traffic = system.traffic
    traffic.skip_entry = 1.0  # type: ignore[attr-defined]
    h = Harness(system.components)
    h.run_until(90 * _S)
    into = [e for e in h.of(PlanEmitted) if e.planner == "straight"]  # type: ignore[attr-defined]
    calls = [e for e in h.of(GoalSet) if e.purpose == "processing"]  # type: ignore[attr-defined]
    assert calls and len(into) >= len(calls)  # every entry, and every exit, is a straight line


def test_each_queue_kind_skips_the_entry_at_its_own_chance(tmp_path: Path) -> None:
    path = tmp_path / "skips.toml"
    path.write_text(
        'name = "skips"\n[defects]\nstraight_line_skips_entry_dq = 0.3\n'
        "straight_line_skips_entry_sq = 0.02\n",
        encoding="utf-8",
    )
    chances = {
        name: assemble(RunConfig(strategy=name, carriers=2, profile=str(path))).traffic.skip_entry  # type: ignore[attr-defined]
        for name in ("fpsp-sq", "fpsp-dq")
    }
    assert chances == {"fpsp-sq": 0.02, "fpsp-dq": 0.3}
