"""Traffic planners for carriers on a grid.

STAP (report, section 4.4.5): space-time A* with token passing. `Grid` is
the static map, `Token` the shared reservations, `plan` the planner and
`conflicts` an independent oracle that checks any set of plans.
"""

from spice.traffic.dynamic_queues import QueueField, QueueFloor, queue_fields, scenario_queue_floor
from spice.traffic.errors import GoalTakenError, TrafficError
from spice.traffic.fpsp import (
    SCHEMES,
    FpspPlanner,
    FpspResult,
    Outcome,
    Scheme,
    plan_path,
    priority_order,
    promote,
)
from spice.traffic.fpsp_check import path_is_clear
from spice.traffic.fpsp_mask import (
    PLAN_RADIUS,
    ROBOT_DISK_RADIUS,
    Path,
    Point,
    prioritised_mask,
    straight_line,
)
from spice.traffic.grid import UNREACHABLE, Grid
from spice.traffic.model import Cell, Plan
from spice.traffic.queue_params import QueueFieldParams
from spice.traffic.reservations import Token
from spice.traffic.stap import HORIZON_FACTOR, plan
from spice.traffic.validate import Conflict, ConflictKind, conflicts

__all__ = [
    "HORIZON_FACTOR",
    "PLAN_RADIUS",
    "ROBOT_DISK_RADIUS",
    "SCHEMES",
    "UNREACHABLE",
    "Cell",
    "Conflict",
    "ConflictKind",
    "FpspPlanner",
    "FpspResult",
    "GoalTakenError",
    "Grid",
    "Outcome",
    "Path",
    "Plan",
    "Point",
    "QueueField",
    "QueueFieldParams",
    "QueueFloor",
    "Scheme",
    "Token",
    "TrafficError",
    "conflicts",
    "path_is_clear",
    "plan",
    "plan_path",
    "prioritised_mask",
    "priority_order",
    "promote",
    "queue_fields",
    "scenario_queue_floor",
    "straight_line",
]
