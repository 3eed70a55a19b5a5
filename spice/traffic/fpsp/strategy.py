"""The `fpsp-sq` and `fpsp-dq` strategies: prioritised spatial A*, static or dynamic queues.

The report's testers rescued stuck carriers by hand in the FPSP runs (report
5.2.2), so both have the operator's rescues; `fpsp-dq` moves its queue points
in potential fields (report 3.5): as the report describes them, or with the
lab profile as the lab's code computed them (`spice.traffic.queues.lab_field`).
"""

from __future__ import annotations

from spice.floor.costmap import build_costmap
from spice.kernel.component import Component
from spice.kernel.roles import Traffic
from spice.kernel.strategies import PlanKind, Site, Strategy
from spice.traffic.fpsp.component import FpspTraffic
from spice.traffic.fpsp.planner import FpspPlanner
from spice.traffic.queues.component import DynamicQueues
from spice.traffic.queues.dynamic import QueueFloor, scenario_queue_floor
from spice.traffic.queues.lab_field import LabQueueFloor

__all__ = ["FPSP_DQ", "FPSP_SQ"]


def _traffic_sq(site: Site) -> Traffic:
    return _traffic(site, site.profile.defects.straight_line_skips_entry_sq)


def _traffic_dq(site: Site) -> Traffic:
    return _traffic(site, site.profile.defects.straight_line_skips_entry_dq)


def _traffic(site: Site, skip_entry: float) -> Traffic:
    planner = FpspPlanner(
        site.part("fpsp.costmap", lambda: build_costmap(site.floor_map, site.geometry.values()))
    )
    return FpspTraffic(
        planner,
        site.geometry,
        site.parking,
        scheme=site.priority,
        seen=site.localiser,
        skip_entry=skip_entry,
        seed=site.seed,
    )


def _queue_points(site: Site) -> Component:
    floor: QueueFloor | LabQueueFloor
    if site.profile.defects.queues_as_lab_code:
        scenario = site.scenario
        stations = {ws.id: ws.geometry() for ws in scenario.workstations}
        floor = LabQueueFloor(scenario.floor_map(), stations)
    else:
        floor = scenario_queue_floor(site.scenario)
    return DynamicQueues(floor, seen=site.localiser)


#: FPSP's own plans are paths; into and out of a workstation it drives straight lines.
_PLANNERS: dict[str, PlanKind] = {"fpsp": "path", "straight": "path"}

FPSP_SQ = Strategy(
    name="fpsp-sq",
    summary="prioritised A* on the costmap with static queue points (report 4.4.4)",
    traffic=_traffic_sq,
    planners=_PLANNERS,
    rescues=True,
)

FPSP_DQ = Strategy(
    name="fpsp-dq",
    summary="prioritised A* with dynamic queue points in potential fields (report 3.5)",
    traffic=_traffic_dq,
    planners=_PLANNERS,
    queues="dynamic",
    queue_points=_queue_points,
    rescues=True,
)
