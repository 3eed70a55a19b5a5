"""The swarm manager node (report 4.4.1): who is in the swarm, and whether they are alive.

Agents register with a unique id; a second registration of an id that is
known and alive is rejected (and the rejection logged). Every agent sends a
heartbeat each second; one silent for more than 10 s becomes unknown, and may
then register again, as a restarted robot did after waiting out the timeout.
"""

from __future__ import annotations

from dataclasses import dataclass

from spice.events import (
    AgentLost,
    Heartbeat,
    Registered,
    RegistrationRejected,
    RegistrationRequested,
    StateChanged,
)
from spice.kernel.component import Component, Emitted, applies, reacts

__all__ = ["HEARTBEAT_TIMEOUT_NS", "AgentRecord", "SwarmManager"]

HEARTBEAT_TIMEOUT_NS = 10_000_000_000


@dataclass(slots=True)
class AgentRecord:
    """What the swarm manager knows of one agent."""

    kind: str
    last_seen_ns: int
    state: str = "STARTUP"
    alive: bool = True


class SwarmManager(Component):
    """The registry of agents; source id `swarm_manager`."""

    name = "swarm_manager"
    memos = ("_oldest_ns",)

    def __init__(self) -> None:
        self.agents: dict[str, AgentRecord] = {}
        self._now = 0
        self._oldest_ns = 0
        """At most the last heartbeat of every live agent: while it is recent, none is lost."""

    def forget(self) -> None:
        """Drop the oldest heartbeat: the next tick looks at every agent."""
        self._oldest_ns = 0

    @reacts
    def _register(self, event: RegistrationRequested) -> Emitted:
        known = self.agents.get(event.agent)
        if known is not None and known.alive:
            return (
                RegistrationRejected(
                    t_ns=event.t_ns,
                    source=self.name,
                    agent=event.agent,
                    kind=event.kind,
                    reason=f"id {event.agent!r} is already registered ({known.kind})",
                ),
            )
        return (Registered(t_ns=event.t_ns, source=self.name, agent=event.agent, kind=event.kind),)

    @applies
    def _add(self, event: Registered) -> None:
        self.agents[event.agent] = AgentRecord(event.kind, event.t_ns)
        self._oldest_ns = min(self._oldest_ns, event.t_ns)

    @applies
    def _beat(self, event: Heartbeat) -> None:
        record = self.agents.get(event.source)
        if record is not None and record.alive:
            record.last_seen_ns = event.t_ns

    @applies
    def _state(self, event: StateChanged) -> None:
        record = self.agents.get(event.source)
        if record is not None:
            record.state = event.new

    @applies
    def _lost(self, event: AgentLost) -> None:
        if event.source == self.name:
            self.agents[event.agent].alive = False

    def tick(self, t_ns: int) -> Emitted:
        """Declare agents whose heartbeat stopped more than 10 s ago unknown."""
        # Heartbeats only move `last_seen_ns` forward, so with the oldest one
        # recent no agent needs looking at: the scan runs about once per 10 s
        # instead of every period.
        if t_ns - self._oldest_ns <= HEARTBEAT_TIMEOUT_NS:
            return ()
        lost = []
        for agent in sorted(self.agents):
            record = self.agents[agent]
            silent = t_ns - record.last_seen_ns
            if record.alive and silent > HEARTBEAT_TIMEOUT_NS:
                lost.append(AgentLost(t_ns=t_ns, source=self.name, agent=agent, silent_ns=silent))
        live = [r.last_seen_ns for r in self.agents.values() if r.alive]
        self._oldest_ns = min(live, default=t_ns)
        return lost
