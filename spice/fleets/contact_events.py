"""The contact events of a simulated period: carrier pairs that have come to touch.

A pair already touching (a `Contact` the log holds and the carriers have not
moved clear of since) makes no new event; walls make theirs where the drive
pushes into them (`spice.fleets.simulator`).
"""

from __future__ import annotations

from collections.abc import Collection

from spice.events import Contact, Event
from spice.sim.contacts import can_escape, carrier_pairs_in_contact, relative_speed
from spice.sim.kinematics import BodyState

__all__ = ["TOUCH_MARGIN", "new_contacts"]

#: Carriers this close beyond touching are in contact (sliding keeps them at the edge).
TOUCH_MARGIN = 0.01


def new_contacts(
    t_ns: int,
    ids: list[str],
    before: list[BodyState],
    proposed: list[BodyState],
    moved: list[BodyState],
    touching: Collection[tuple[str, str]],
    radius: float,
    source: str = "sim",
) -> list[Event]:
    """A Contact for each pair touching after this period that was not touching already."""
    # Sliding keeps touching carriers at the contact distance, so touching
    # is "within half a centimetre of it".
    reach = radius + TOUCH_MARGIN / 2
    now = carrier_pairs_in_contact([b.x for b in moved], [b.y for b in moved], reach)
    if not now:
        return []
    was = {p for p in now if (ids[p[0]], ids[p[1]]) in touching}
    out: list[Event] = []
    for i, j in now:
        if (i, j) in was:
            continue
        a, b = moved[i], moved[j]
        out.append(
            Contact(
                t_ns=t_ns,
                source=source,
                a=ids[i],
                b=ids[j],
                relative_speed=max(relative_speed(before[i], before[j]), 0.0),
                a_can_escape=can_escape(proposed[i], (b.x, b.y), reach),
                b_can_escape=can_escape(proposed[j], (a.x, a.y), reach),
            )
        )
    return out
