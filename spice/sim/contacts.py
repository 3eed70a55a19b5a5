"""Contacts between carriers and with the static world, and the simulator's response to them.

Carriers are discs of the PolyBot radius, 0.22 m around the wheel axle
(report, sections 4.4.5 and 5.3). Two discs are in contact when their centres
are closer than 2 radius; touching exactly is not contact. The static world is
an occupancy grid (True = blocked, `blocked[iy, ix]` as in `spice.floor`) and
workstation footprints as polygons.

The response (`resolve`) reproduces the two kinds of collision of the report
(section 5.2.2): a move that would make a carrier overlap another is not
taken, unless it does not bring the two closer, so two robots facing each
other and both driving forwards are stuck for good (a "fatal collision",
"the robots are unable to move further"), while a robot whose motion takes it
away, e.g. after a scrape, goes on (a "small collision", "able to continue
moving"). A move that would overlap the static world is never taken.
`can_escape` tells the two apart for a contact event, `relative_speed` gives
its closing speed. For the static check once per carrier and tick,
`spice.sim.world.StaticWorld` answers what `spice.floor.discs` does from
scratch, about ten times faster.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from functools import lru_cache
from typing import NamedTuple

import numpy as np
import numpy.typing as npt

from spice.sim.kinematics import BodyState

__all__ = [
    "Resolution",
    "can_escape",
    "carrier_pairs_in_contact",
    "neighbours",
    "relative_speed",
    "resolve",
    "slide",
]


@lru_cache(maxsize=64)
def _pairs(n: int) -> tuple[npt.NDArray[np.intp], npt.NDArray[np.intp]]:
    """All (i, j) with i < j < n in lexicographic order; cached, the fleet size rarely changes."""
    i, j = np.triu_indices(n, k=1)
    return i, j


def carrier_pairs_in_contact(
    xs: npt.ArrayLike, ys: npt.ArrayLike, radius: float
) -> list[tuple[int, int]]:
    """Every pair (i, j), i < j, of discs at (xs[k], ys[k]) closer than 2 radius; sorted.

    Vectorised over the n (n - 1) / 2 pairs. With radius + margin / 2 it also
    finds the neighbours within `margin` of contact, e.g. the carriers worth
    passing to `resolve` in a tick.
    """
    x = np.asarray(xs, dtype=np.float64)
    y = np.asarray(ys, dtype=np.float64)
    if x.shape != y.shape or x.ndim != 1:
        raise ValueError(f"xs and ys must be 1-D and of one length, not {x.shape} and {y.shape}")
    i, j = _pairs(len(x))
    dx, dy = x[i] - x[j], y[i] - y[j]
    close = dx * dx + dy * dy < (2.0 * radius) ** 2
    return list(zip(i[close].tolist(), j[close].tolist(), strict=True))


def neighbours(points: Sequence[tuple[float, float]], reach: float) -> list[list[int]]:
    """For each point, the indices of the others closer than `reach`, ascending.

    Through a uniform grid of `reach` cells: each point is compared with the
    points of its own and the eight cells round it only, so a fleet costs in
    proportion to its size and its crowding, not to every pair.
    """
    cells: dict[tuple[int, int], list[int]] = {}
    keys = []
    for i, (x, y) in enumerate(points):
        key = (math.floor(x / reach), math.floor(y / reach))
        keys.append(key)
        cells.setdefault(key, []).append(i)
    limit = reach * reach
    out: list[list[int]] = []
    for i, (x, y) in enumerate(points):
        cx, cy = keys[i]
        near = [
            j
            for gx in (cx - 1, cx, cx + 1)
            for gy in (cy - 1, cy, cy + 1)
            for j in cells.get((gx, gy), ())
            if j != i and (x - points[j][0]) ** 2 + (y - points[j][1]) ** 2 < limit
        ]
        near.sort()
        out.append(near)
    return out


class Resolution(NamedTuple):
    """What `resolve` decided: unpacks as (state, blocked, by, static).

    `by` lists the indices into `others_xy` that refused the move, ascending;
    `static` says whether the static world did.
    """

    state: BodyState
    blocked: bool
    by: tuple[int, ...] = ()
    static: bool = False


def resolve(
    prev: BodyState,
    proposed: BodyState,
    others_xy: Iterable[tuple[float, float]],
    radius: float,
    static_hit: bool = False,
) -> Resolution:
    """Take the move prev -> proposed, or refuse it because of a contact.

    Against each other carrier at (ox, oy) the move is refused when the
    proposed position is in contact (closer than 2 radius) AND closer to it
    than `prev` was; moving away, sideways at a constant distance or turning
    on the spot is always allowed, so overlapping carriers can separate. It is
    refused too when `static_hit` (the caller's verdict on the proposed
    position against the static world, e.g. `StaticWorld.hits`); a carrier is
    never moved into the static world, so it never needs to get out of it.

    A refused move keeps prev's position, takes the proposed heading and
    omega (turning in place cannot create an overlap of discs) and sets v to
    0: the drive stalls. A carrier moves at most v_max dt = 0.04 m a tick,
    far less than a disc, so no move passes through another carrier.

    Pass the others' positions at the start of the tick to make each
    carrier's outcome independent of the order they are resolved in; two
    carriers closing the same gap in one tick may then overlap by up to their
    two steps, and only separating moves are allowed until they are apart.
    Passing already-resolved positions (in sorted id order) avoids that
    overlap at the price of order dependence. `others_xy` is iterated once:
    pass a list of float pairs (`array.tolist()`), only the nearby carriers if
    there are many (see `carrier_pairs_in_contact`).
    """
    limit = 4.0 * radius * radius
    px, py, qx, qy = prev.x, prev.y, proposed.x, proposed.y
    by: list[int] = []
    for k, (ox, oy) in enumerate(others_xy):
        dx, dy = qx - ox, qy - oy
        new = dx * dx + dy * dy
        if new < limit and new < (px - ox) ** 2 + (py - oy) ** 2:
            by.append(k)
    if not by and not static_hit:
        return Resolution(proposed, False)
    stalled = BodyState(px, py, proposed.theta, 0.0, proposed.omega)
    return Resolution(stalled, True, tuple(by), static_hit)


def can_escape(state: BodyState, other_xy: tuple[float, float], radius: float) -> bool:
    """Whether the carrier, moving on as it is trying to, leaves its contact with `other_xy`.

    Pass the state the carrier is trying to reach (`step`'s result before
    `resolve`): its position and its v, the direction of travel being the
    heading (sign of v: backwards when reversing). True when that position
    is not in contact with the other (nothing holds it there) or when its
    direction of travel has a positive component away from the other's
    centre, i.e. driving on increases the separation. False for a carrier in
    contact that stands (v = 0) or drives towards the other. Both carriers of
    a contact False is the report's "fatal collision" (section 5.2.2): neither
    will get free without a new command; otherwise a "small collision".
    """
    dx, dy = state.x - other_xy[0], state.y - other_xy[1]
    if dx * dx + dy * dy >= 4.0 * radius * radius:
        return True
    if dx == 0.0 and dy == 0.0:
        return state.v != 0.0  # on top of each other: any motion separates them
    return state.v * (math.cos(state.theta) * dx + math.sin(state.theta) * dy) > 0.0


def relative_speed(a: BodyState, b: BodyState) -> float:
    """Closing speed of a and b along the line of their centres, m/s, positive when approaching.

    From the drives' velocities (v along the heading). For coincident centres
    every direction is the line of centres: the relative speed itself.
    """
    dx, dy = a.x - b.x, a.y - b.y
    dvx = a.v * math.cos(a.theta) - b.v * math.cos(b.theta)
    dvy = a.v * math.sin(a.theta) - b.v * math.sin(b.theta)
    distance = math.hypot(dx, dy)
    if distance == 0.0:
        return math.hypot(dvx, dvy)
    return -(dx * dvx + dy * dvy) / distance


def slide(
    prev: BodyState, proposed: BodyState, others: list[tuple[float, float]], radius: float
) -> BodyState:
    """The move with its component towards each carrier it would touch taken out.

    Two carriers that scrape slide along each other and go on (the report's
    "small collision"); a move straight at another carrier has nothing left
    and stalls in `resolve` (a "fatal collision": facing each other, both
    driving forwards).
    """
    mx, my = proposed.x - prev.x, proposed.y - prev.y
    limit = 4.0 * radius * radius
    touched = False
    for ox, oy in others:
        dx, dy = ox - prev.x, oy - prev.y
        if (proposed.x - ox) ** 2 + (proposed.y - oy) ** 2 >= limit:
            continue
        norm = math.hypot(dx, dy)
        if norm == 0.0:
            continue
        ux, uy = dx / norm, dy / norm
        towards = mx * ux + my * uy
        if towards > 0.0:
            mx, my = mx - towards * ux, my - towards * uy
            touched = True
    if not touched:
        return proposed
    return BodyState(prev.x + mx, prev.y + my, proposed.theta, proposed.v, proposed.omega)
