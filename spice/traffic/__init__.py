"""Traffic planners for carriers on a grid.

STAP (report, section 4.4.5): space-time A* with token passing. `Grid` is
the static map, `Token` the shared reservations, `plan` the planner and
`conflicts` an independent oracle that checks any set of plans.
"""

from spice.traffic.errors import GoalTakenError, TrafficError
from spice.traffic.grid import UNREACHABLE, Grid
from spice.traffic.model import Cell, Plan
from spice.traffic.reservations import Token
from spice.traffic.stap import HORIZON_FACTOR, plan
from spice.traffic.validate import Conflict, ConflictKind, conflicts

__all__ = [
    "HORIZON_FACTOR",
    "UNREACHABLE",
    "Cell",
    "Conflict",
    "ConflictKind",
    "GoalTakenError",
    "Grid",
    "Plan",
    "Token",
    "TrafficError",
    "conflicts",
    "plan",
]
