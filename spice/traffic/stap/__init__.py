"""STAP, report 4.4.5: space-time A* with token passing on the 0.5 m grid.

`Grid` is the static map, `Token` the shared reservations, `plan` the
planner, `stap_layout` the lab's floor as cells; `component.StapTraffic`
runs it in the live system and `strategy.STAP` registers it.
"""

from spice.traffic.stap.grid import UNREACHABLE, Grid
from spice.traffic.stap.layout import StapLayout, StationCells, stap_layout
from spice.traffic.stap.planner import HORIZON_FACTOR, plan
from spice.traffic.stap.reservations import Token

__all__ = [
    "HORIZON_FACTOR",
    "UNREACHABLE",
    "Grid",
    "StapLayout",
    "StationCells",
    "Token",
    "plan",
    "stap_layout",
]
