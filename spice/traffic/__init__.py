"""Traffic: the planners that keep carriers apart, and the queue points they wait at.

Each strategy of the report is a subpackage: `stap` (space-time A* with token
passing, report 4.4.5), `fpsp` (fixed-priority spatial A*, report 4.4.4) and
`queues` (static and dynamic queue points, report 3.5 and 4.5). Shared here:
the plan model (`Cell`, `Plan`) and `conflicts`, an independent oracle that
checks any set of grid plans and that no planner imports.
"""

from spice.traffic.errors import GoalTakenError, TrafficError
from spice.traffic.model import Cell, Plan
from spice.traffic.validate import Conflict, ConflictKind, conflicts

__all__ = [
    "Cell",
    "Conflict",
    "ConflictKind",
    "GoalTakenError",
    "Plan",
    "TrafficError",
    "conflicts",
]
