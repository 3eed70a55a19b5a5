"""Task allocation every 10 s in a fixed cycle; workstation allocation by two strategies."""

from __future__ import annotations

import pytest

from spice.events import (
    QueueReleased,
    Registered,
    StateChanged,
    TaskAssigned,
    WorkstationAssigned,
    WorkstationRequested,
    WorkstationUnavailable,
)
from spice.production.products import VARIANTS
from spice.swarm import TaskAllocator, WorkstationAllocator
from spice.swarm.allocators import Station
from tests.harness import Harness

_S = 1_000_000_000


def ready(h: Harness, carrier: str, t: int = 0) -> None:
    h.emit(
        Registered(t_ns=t, source="swarm_manager", agent=carrier, kind="carrier"),
        StateChanged(t_ns=t, source=carrier, old="STARTUP", new="READY_FOR_TASK"),
    )


def test_tasks_cycle_the_four_variants_every_ten_seconds() -> None:
    h = Harness([TaskAllocator()])
    for c in ("polybot02", "polybot01"):
        ready(h, c)
    h.run_until(1)
    first = h.of(TaskAssigned)
    assert [(e.carrier, e.task_id) for e in first] == [("polybot01", 0), ("polybot02", 1)]
    for c in ("polybot01", "polybot02"):
        h.emit(StateChanged(t_ns=5 * _S, source=c, old="FIND_WORKSTATION", new="READY_FOR_TASK"))
    h.run_until(10 * _S)
    assert len(h.of(TaskAssigned)) == 2  # nothing between the 10 s ticks
    h.run_until(10 * _S + 1)
    tasks = h.of(TaskAssigned)
    assert [e.variant for e in tasks] == list(VARIANTS)
    assert tasks[-1].stages == (("lid",), ("drill", "fuses"), ("back_cover",))


STATIONS = [
    Station("near_lid", "lid", 1.0, 0.0, 5.0, 3),
    Station("far_lid", "lid", 4.0, 0.0, 5.0, 3),
    Station("fuses_cell", "fuses", 2.0, 0.0, 5.0, 3),
]


def allocator(strategy: str) -> tuple[Harness, WorkstationAllocator]:
    a = WorkstationAllocator(STATIONS, strategy)
    h = Harness([a])
    for s in STATIONS:
        h.emit(Registered(t_ns=0, source="swarm_manager", agent=s.id, kind=s.type))
    return h, a


def request(h: Harness, carrier: str, types: tuple[str, ...] = ("lid",)) -> object:
    return h.emit(
        WorkstationRequested(
            t_ns=0, source=carrier, carrier=carrier, task_id=0, types=types, x=0.0, y=0.0
        )
    )[0]


def test_nearest_takes_the_closest_workstation_of_the_types() -> None:
    h, _ = allocator("nearest")
    answer = request(h, "c1", ("lid", "fuses"))
    assert isinstance(answer, WorkstationAssigned) and answer.workstation == "near_lid"
    assert answer.score == pytest.approx(1.0)


def test_shortest_wait_counts_the_queue() -> None:
    h, _ = allocator("shortest-wait")
    picks = [request(h, f"c{i}") for i in range(3)]
    # near_lid costs 2.5 s of travel plus 5 s per carrier already there, far_lid 10 s:
    # near_lid takes two carriers (2.5 s, 7.5 s) before far_lid wins (10 s < 12.5 s).
    assert [p.workstation for p in picks] == ["near_lid", "near_lid", "far_lid"]  # type: ignore[attr-defined]


def test_a_full_workstation_is_not_chosen_and_waiting_requests_are_served_in_order() -> None:
    h, a = allocator("nearest")
    picks = [request(h, f"c{i}") for i in range(8)]
    names = [getattr(p, "workstation", None) for p in picks]
    assert names == ["near_lid"] * 3 + ["far_lid"] * 3 + [None, None]
    assert isinstance(picks[-1], WorkstationUnavailable)
    assert a.waiting == ["c6", "c7"]
    freed = h.emit(
        QueueReleased(
            t_ns=1, source="near_lid", carrier="c0", workstation="near_lid", slot=0, reason="exited"
        )
    )
    served = [e for e in freed if isinstance(e, WorkstationAssigned)]
    assert [(e.carrier, e.workstation) for e in served] == [("c6", "near_lid")]
    assert a.waiting == ["c7"]
    assert a.load == {"far_lid": 3, "fuses_cell": 0, "near_lid": 3}


def test_a_waiting_carrier_that_gives_up_is_forgotten() -> None:
    h, a = allocator("nearest")
    for i in range(7):
        request(h, f"c{i}")
    h.emit(StateChanged(t_ns=1, source="c6", old="FIND_WORKSTATION", new="ERROR"))
    assert a.waiting == []
    h.emit(
        QueueReleased(
            t_ns=2, source="near_lid", carrier="c0", workstation="near_lid", slot=0, reason="exited"
        )
    )
    assert a.load["near_lid"] == 2


def test_an_unknown_strategy_is_refused() -> None:
    with pytest.raises(ValueError, match="shortest-wait"):
        WorkstationAllocator(STATIONS, "random")


@pytest.mark.parametrize("redo", [True, False])
def test_a_lost_carriers_task_goes_to_the_next_ready_carrier_when_asked(redo: bool) -> None:
    from spice.events import AgentLost, TaskAborted

    h = Harness([TaskAllocator(redo_lost=redo)])
    for c in ("polybot01", "polybot02"):
        ready(h, c)
    h.run_until(1)
    assert [(e.carrier, e.task_id) for e in h.of(TaskAssigned)] == [("polybot01", 0),
                                                                    ("polybot02", 1)]  # fmt: skip
    h.emit(AgentLost(t_ns=3 * _S, source="swarm_manager", agent="polybot02", silent_ns=11 * _S))
    (aborted,) = h.of(TaskAborted)
    assert (aborted.carrier, aborted.task_id) == ("polybot02", 1)
    h.emit(StateChanged(t_ns=5 * _S, source="polybot01", old="EXIT_WORKSTATION",
                        new="READY_FOR_TASK"))  # fmt: skip
    h.run_until(10 * _S + 1)
    last = h.of(TaskAssigned)[-1]
    # Redone from its first step by the carrier that is free, else the next new task.
    names = list(VARIANTS)
    expected = (1, names[1]) if redo else (2, names[2])
    assert (last.carrier, last.task_id, last.variant) == ("polybot01", *expected)
    h.emit(StateChanged(t_ns=15 * _S, source="polybot01", old="EXIT_WORKSTATION",
                        new="READY_FOR_TASK"))  # fmt: skip
    h.run_until(20 * _S + 1)
    assert h.of(TaskAssigned)[-1].task_id == (2 if redo else 3)  # the redone task once only
