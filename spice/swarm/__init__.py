"""The swarm manager layer: the registry of agents and the task and workstation allocators."""

from spice.swarm.allocators import ALLOCATORS, TaskAllocator, WorkstationAllocator
from spice.swarm.manager import HEARTBEAT_TIMEOUT_NS, SwarmManager

__all__ = [
    "ALLOCATORS",
    "HEARTBEAT_TIMEOUT_NS",
    "SwarmManager",
    "TaskAllocator",
    "WorkstationAllocator",
]
