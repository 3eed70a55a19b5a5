"""The swarm manager: unique ids, heartbeats, the 10 s timeout and re-registration."""

from __future__ import annotations

from spice.events import AgentLost, Heartbeat, Registered, RegistrationRejected
from spice.events import RegistrationRequested as Request
from spice.swarm import HEARTBEAT_TIMEOUT_NS, SwarmManager
from tests.harness import Harness

_S = 1_000_000_000


def test_a_duplicate_id_is_rejected_and_the_rejection_logged() -> None:
    h = Harness([SwarmManager()])
    first = h.emit(Request(t_ns=0, source="polybot03", agent="polybot03", kind="carrier"))
    again = h.emit(Request(t_ns=0, source="impostor", agent="polybot03", kind="carrier"))
    assert isinstance(first[0], Registered)
    assert isinstance(again[0], RegistrationRejected)
    assert "already registered" in again[0].reason


def test_silence_makes_an_agent_unknown_and_it_may_register_again() -> None:
    manager = SwarmManager()
    h = Harness([manager])
    h.emit(Request(t_ns=0, source="polybot03", agent="polybot03", kind="carrier"))
    for t in range(1, 4):
        h.emit(Heartbeat(t_ns=t * _S, source="polybot03"))
    h.run_until(3 * _S + HEARTBEAT_TIMEOUT_NS)
    assert h.of(AgentLost) == []  # exactly 10 s of silence is still alive
    h.run_until(3 * _S + HEARTBEAT_TIMEOUT_NS + 2 * 100_000_000)
    lost = h.of(AgentLost)
    assert len(lost) == 1 and lost[0].agent == "polybot03"
    assert not manager.agents["polybot03"].alive
    back = h.emit(
        Request(t_ns=h.loop.now_ns, source="polybot03", agent="polybot03", kind="carrier")
    )
    assert isinstance(back[0], Registered)
    assert manager.agents["polybot03"].alive
