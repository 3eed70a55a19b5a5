"""Workstation and carrier state machines together, on the real lab scenario."""

from __future__ import annotations

from pathlib import Path

from spice.events import (
    AgentLost,
    FaultInjected,
    QueueReleased,
    StateChanged,
    TaskAborted,
)
from spice.fleets.operator import Operator
from spice.kernel.config import RunConfig
from spice.log import read_events
from spice.runtime.assemble import assemble
from spice.runtime.simulation import simulate
from spice.scenario import load_scenario
from tests.harness import Harness

_S = 1_000_000_000

WORKSTATION_CYCLE = ["READY_FOR_ROBOT", "ROBOT_ENTERING", "PROCESSING", "ROBOT_EXITING"]
CARRIER_STATES = {
    "STARTUP",
    "READY_FOR_TASK",
    "FIND_WORKSTATION",
    "REGISTER_WORK",
    "ENQUEUED",
    "ENTER_WORKSTATION",
    "PROCESSING",
    "EXIT_WORKSTATION",
    "ERROR",
}


def test_state_machines_follow_their_transitions(tmp_path: Path) -> None:
    simulate(RunConfig(carriers=4, duration_s=240), tmp_path / "run.mcap")
    changes = [e for e in read_events(tmp_path / "run.mcap") if isinstance(e, StateChanged)]
    last: dict[str, str] = {}
    for e in changes:
        assert last.get(e.source, "STARTUP") == e.old, e  # every change starts where it was
        last[e.source] = e.new
        if e.source.endswith("_cell"):
            if e.old != "STARTUP":
                i = WORKSTATION_CYCLE.index(e.old)
                assert e.new == WORKSTATION_CYCLE[(i + 1) % 4] or e.new == "READY_FOR_ROBOT"
        else:
            assert e.new in CARRIER_STATES


def test_a_carrier_whose_heartbeat_stops_is_dropped_and_its_queue_point_freed() -> None:
    system = assemble(RunConfig(carriers=2, duration_s=120), load_scenario("lab"))
    operator = system.operator
    assert isinstance(operator, Operator)
    h = Harness(system.components)
    h.loop.run(lambda: 15 * _S)
    queued = [e for e in h.log if type(e).__name__ == "QueueAssigned"]
    assert queued, "a carrier should be queued after 15 s"
    victim = queued[0].carrier  # type: ignore[attr-defined]
    h.emit(FaultInjected(t_ns=h.loop.now_ns, source="faults", target=victim, kind="disconnect"))
    h.loop.run(lambda: 40 * _S)
    released = [e for e in h.of(QueueReleased) if e.carrier == victim]  # type: ignore[attr-defined]
    assert released and released[0].reason == "heartbeat lost"  # type: ignore[attr-defined]
    lost = [e for e in h.of(AgentLost) if e.agent == victim]  # type: ignore[attr-defined]
    assert lost, "the swarm manager declares it unknown after 10 s"
    # Its task goes with it: written off by the task allocator, not left assigned.
    aborted = [e for e in h.of(TaskAborted) if e.carrier == victim]  # type: ignore[attr-defined]
    assert [(e.source, e.t_ns) for e in aborted] == [("task_allocator", lost[0].t_ns)]
    assert aborted[0].reason.startswith("carrier lost")  # type: ignore[attr-defined]
    # Back online, its state manager restarts and registers anew; no second abort.
    h.emit(FaultInjected(t_ns=h.loop.now_ns, source="faults", target=victim, kind="reconnect"))
    assert len([e for e in h.of(TaskAborted) if e.carrier == victim]) == 1  # type: ignore[attr-defined]
    h.loop.run(lambda: 60 * _S)
    states = [e.new for e in h.of(StateChanged) if e.source == victim]  # type: ignore[attr-defined]
    assert "READY_FOR_TASK" in states[states.index("STARTUP") :]
    assert operator.end_ns > 40 * _S


def test_a_link_blip_is_no_restart_and_a_long_one_is_no_rescue() -> None:
    """Issue 17 item 10: a 3 s blip made the carrier abort its task and its re-registration
    was rejected for 10 s; a carrier away for good was "rescued" every 20 s."""
    system = assemble(RunConfig(strategy="fpsp-sq", carriers=2, duration_s=200),
                      load_scenario("lab"))  # fmt: skip
    h = Harness(system.components)
    h.loop.run(lambda: 15 * _S)
    queued = [e for e in h.log if type(e).__name__ == "QueueAssigned"]
    victim = queued[0].carrier  # type: ignore[attr-defined]
    h.emit(FaultInjected(t_ns=h.loop.now_ns, source="faults", target=victim, kind="disconnect"))
    h.loop.run(lambda: 18 * _S)
    h.emit(FaultInjected(t_ns=h.loop.now_ns, source="faults", target=victim, kind="reconnect"))
    h.loop.run(lambda: 40 * _S)
    mine = [e for e in h.log if getattr(e, "carrier", getattr(e, "agent", None)) == victim]
    kinds = {type(e).__name__ for e in mine}
    assert not kinds & {"TaskAborted", "RegistrationRejected", "AgentLost"}
    assert not [e for e in mine if getattr(e, "reason", "") == "heartbeat lost"]
    assert "STARTUP" not in [e.new for e in h.of(StateChanged) if e.source == victim]  # type: ignore[attr-defined]
    # Now away for good: written off once, never lifted by the operator.
    h.emit(FaultInjected(t_ns=h.loop.now_ns, source="faults", target=victim, kind="disconnect"))
    h.loop.run(lambda: 200 * _S)
    lifts = [e for e in h.of(FaultInjected) if e.kind == "moved_clear" and e.target == victim]  # type: ignore[attr-defined]
    assert lifts == []
    aborted = [e for e in h.of(TaskAborted) if e.carrier == victim]  # type: ignore[attr-defined]
    assert len(aborted) <= 1 and all(e.source == "task_allocator" for e in aborted)


def _readiness(log: Path) -> list[bool]:
    """For each CarrierReady of a run: whether its carrier had reached its queue point."""
    from spice.events import CarrierReady, GoalReached, GoalSet

    on_point: dict[str, bool] = {}
    out = []
    for e in read_events(log):
        if isinstance(e, GoalSet):
            on_point[e.carrier] = False
        elif isinstance(e, GoalReached) and e.purpose == "queue":
            on_point[e.carrier] = True
        elif isinstance(e, CarrierReady):
            out.append(on_point[e.carrier])
    return out


def test_the_lab_stap_robots_are_ready_only_on_their_queue_point(tmp_path: Path) -> None:
    # The lab's STAP navigator never sent the 1 m readiness (profiles.Defects): with the
    # switch a STAP carrier says it is ready once on its point; FPSP's still say so
    # within 1 m of theirs, and without the switch STAP's do too.
    on = tmp_path / "on.toml"
    on.write_text('name = "on"\n[defects]\nstap_ready_at_queue_point = true\n')
    seen = {}
    for strategy, profile in (("stap", str(on)), ("stap", "ideal"), ("fpsp-sq", str(on))):
        log = tmp_path / f"{strategy}-{Path(profile).stem}.mcap"
        simulate(RunConfig(strategy=strategy, carriers=3, duration_s=150, profile=profile), log)
        seen[strategy, Path(profile).stem] = _readiness(log)
    assert seen["stap", "on"] and all(seen["stap", "on"])
    assert not all(seen["stap", "ideal"])
    assert not all(seen["fpsp-sq", "on"])
