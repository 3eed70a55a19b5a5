"""The shop floor: occupancy maps, the planner grid, polygons and workstation geometry.

`load_map` reads a ROS `map_server` map (YAML + PGM), or a MovingAI benchmark grid
(`.map`, `load_movingai`), into an `OccupancyMap`;
`inflate` and `planner_grid` derive the blocked cells and the space-time
planner's 0.5 m grid from it; `point_in_polygon` and `free_space_polygon`
answer "is this on the floor"; `workstation_geometry` places a workstation's
gantry, footprint and static queue points; `layout_problems` checks a whole
layout against a map.
"""

from spice.floor._frame import Pose2D, RasterFrame
from spice.floor.costmap import (
    APRON_COST,
    LETHAL,
    Costmap,
    build_costmap,
)
from spice.floor.discs import disc_hits_grid, disc_hits_polygon
from spice.floor.grid import (
    CARRIER_RADIUS,
    PLANNER_CELL,
    PlannerGrid,
    grid_from_map,
    inflate,
    planner_grid,
)
from spice.floor.layout import MIN_QUEUE_GAP, LayoutProblem, layout_problems
from spice.floor.movingai import load_map, load_movingai
from spice.floor.occupancy import FREE, OCCUPIED, UNKNOWN, OccupancyMap, load_map_server
from spice.floor.polygon import free_space_polygon, outline, point_in_polygon, polygon_area
from spice.floor.workstation_geometry import (
    GANTRY_LENGTH,
    QUEUE_OFFSET,
    QUEUE_POINTS,
    QUEUE_SPACING,
    QueueSide,
    WorkstationGeometry,
    footprint_clearance,
    workstation_geometry,
)

__all__ = [
    "APRON_COST",
    "CARRIER_RADIUS",
    "FREE",
    "GANTRY_LENGTH",
    "LETHAL",
    "MIN_QUEUE_GAP",
    "OCCUPIED",
    "PLANNER_CELL",
    "QUEUE_OFFSET",
    "QUEUE_POINTS",
    "QUEUE_SPACING",
    "UNKNOWN",
    "Costmap",
    "LayoutProblem",
    "OccupancyMap",
    "PlannerGrid",
    "Pose2D",
    "QueueSide",
    "RasterFrame",
    "WorkstationGeometry",
    "build_costmap",
    "disc_hits_grid",
    "disc_hits_polygon",
    "footprint_clearance",
    "free_space_polygon",
    "grid_from_map",
    "inflate",
    "layout_problems",
    "load_map",
    "load_map_server",
    "load_movingai",
    "outline",
    "planner_grid",
    "point_in_polygon",
    "polygon_area",
    "workstation_geometry",
]
