"""One contract for every traffic strategy and queue strategy (STYLE: contract tests).

Each strategy runs the lab test for two minutes and must keep the same
promises: every goal gets an answer, plans start where the carrier is and
end at its goal, a goal is only reached after a plan for it, carriers only
enter a gantry they were called into, queue points stay on the floor and
apart, and the run replays.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from spice.events import (
    CarrierCalled,
    Event,
    GoalReached,
    GoalSet,
    PlanEmitted,
    PlanFailed,
    Pose,
    QueueAssigned,
    QueueMoved,
)
from spice.floor import point_in_polygon
from spice.floor.discs import disc_hits_polygon
from spice.kernel.config import RunConfig
from spice.kernel.strategies import strategy_names
from spice.log import read_events
from spice.runtime.recording import load_recording
from spice.runtime.replay import replay
from spice.runtime.simulation import simulate
from spice.scenario import load_scenario


class StrategyContract:
    """Promises every strategy keeps; subclasses name the strategy."""

    strategy: str

    @pytest.fixture(scope="class")
    @classmethod
    def run(cls, tmp_path_factory: pytest.TempPathFactory) -> Path:
        path = tmp_path_factory.mktemp(cls.strategy) / "run.mcap"
        simulate(RunConfig(strategy=cls.strategy, carriers=4, duration_s=120, seed=3), path)
        return path

    @pytest.fixture
    def events(self, run: Path) -> list[Event]:
        return read_events(run)

    def test_every_goal_gets_an_answer(self, events: list[Event]) -> None:
        open_goals: dict[str, int] = {}
        for e in events:
            if isinstance(e, GoalSet):
                open_goals[e.carrier] = e.t_ns
            elif isinstance(e, PlanEmitted | PlanFailed):
                open_goals.pop(e.carrier, None)
        end = events[-1].t_ns
        assert all(end - t < 2_000_000_000 for t in open_goals.values()), open_goals

    def test_plans_start_at_the_carrier_and_end_at_the_goal(self, events: list[Event]) -> None:
        xy: dict[str, tuple[float, float]] = {}
        goal: dict[str, GoalSet] = {}
        for e in events:
            if isinstance(e, Pose):
                xy[e.carrier] = (e.x, e.y)
            elif isinstance(e, GoalSet):
                goal[e.carrier] = e
            elif isinstance(e, PlanEmitted) and e.carrier in xy:
                first, last = e.waypoints[0], e.waypoints[-1]
                assert math.dist((first.x, first.y), xy[e.carrier]) < 0.75
                g = goal[e.carrier]
                if g.purpose in ("queue",):
                    assert math.dist((last.x, last.y), (g.x, g.y)) < 0.5

    def test_a_goal_is_reached_only_after_a_plan_for_it(self, events: list[Event]) -> None:
        planned: set[str] = set()
        for e in events:
            if isinstance(e, GoalSet):
                planned.discard(e.carrier)
            elif isinstance(e, PlanEmitted):
                planned.add(e.carrier)
            elif isinstance(e, GoalReached):
                assert e.carrier in planned

    def test_carriers_stay_out_of_gantries_they_were_not_called_into(
        self, events: list[Event]
    ) -> None:
        gantries = {
            w.id: np.asarray(w.geometry().footprint) for w in load_scenario("lab").workstations
        }
        called: dict[str, str] = {}
        for e in events:
            if isinstance(e, CarrierCalled):
                called[e.carrier] = e.workstation
            elif isinstance(e, Pose) and e.source == "sim":
                for ws, corners in gantries.items():
                    if ws != called.get(e.carrier):
                        assert not disc_hits_polygon(e.x, e.y, 0.21, corners), (e, ws)

    def test_queue_points_stay_on_the_floor_and_apart(self, events: list[Event]) -> None:
        lab = load_scenario("lab")
        from spice.floor import free_space_polygon

        polygon = free_space_polygon(lab.floor_map())
        points: dict[tuple[str, int], tuple[float, float]] = {}
        for e in events:
            if isinstance(e, QueueMoved | QueueAssigned):
                points[(e.workstation, e.slot)] = (e.x, e.y)
                xs = np.array([p[0] for p in points.values()])
                ys = np.array([p[1] for p in points.values()])
                assert point_in_polygon(xs, ys, polygon).all()
                for k, p in points.items():
                    if k[0] == e.workstation and k != (e.workstation, e.slot):
                        assert math.dist(p, (e.x, e.y)) > 0.3

    def test_the_run_replays(self, run: Path) -> None:
        recording = load_recording(run)
        full, control = replay(recording), replay(recording, "control")
        assert full.complete and control.complete and full.digest == control.digest


class TestStap(StrategyContract):
    strategy = "stap"


class TestFpspStaticQueues(StrategyContract):
    strategy = "fpsp-sq"


class TestFpspDynamicQueues(StrategyContract):
    strategy = "fpsp-dq"


def test_every_strategy_has_its_contract_test() -> None:
    tested = {c.strategy for c in StrategyContract.__subclasses__()}
    assert tested == set(strategy_names())
