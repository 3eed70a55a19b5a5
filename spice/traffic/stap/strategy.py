"""The `stap` strategy: space-time A* with token passing and static queue points."""

from __future__ import annotations

from spice.kernel.roles import Traffic
from spice.kernel.strategies import Site, Strategy
from spice.traffic.stap.component import StapTraffic
from spice.traffic.stap.layout import StapLayout, stap_layout

__all__ = ["STAP", "layout_of"]


def layout_of(site: Site) -> StapLayout:
    """The site's floor as STAP cells, built once per site."""
    return site.part("stap.layout", lambda: stap_layout(site.scenario))


def _traffic(site: Site) -> Traffic:
    return StapTraffic(layout_of(site), seen=site.localiser)


STAP = Strategy(
    name="stap",
    summary="space-time A* with token passing on the 0.5 m grid (report 4.4.5)",
    traffic=_traffic,
    planners={"stap": "steps"},
)
