"""FPSP, report 4.4.4: prioritised A* on the costmap, the wait condition, straight lines.

`FpspPlanner` plans one request against the higher-priority plans and the
other carriers (`mask`, `graph`, `search`); `path_is_clear` is its own check;
`component.FpspTraffic` runs it in the live system and `strategy` registers
`fpsp-sq` and `fpsp-dq`.
"""

from spice.traffic.fpsp.check import path_is_clear
from spice.traffic.fpsp.mask import (
    PLAN_RADIUS,
    ROBOT_DISK_RADIUS,
    Path,
    Point,
    prioritised_mask,
    straight_line,
)
from spice.traffic.fpsp.planner import (
    SCHEMES,
    FpspPlanner,
    FpspResult,
    Outcome,
    Scheme,
    plan_path,
    priority_order,
    promote,
)

__all__ = [
    "PLAN_RADIUS",
    "ROBOT_DISK_RADIUS",
    "SCHEMES",
    "FpspPlanner",
    "FpspResult",
    "Outcome",
    "Path",
    "Point",
    "Scheme",
    "path_is_clear",
    "plan_path",
    "prioritised_mask",
    "priority_order",
    "promote",
    "straight_line",
]
