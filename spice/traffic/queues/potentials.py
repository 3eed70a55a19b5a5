"""The potentials of the dynamic queue points and the distances they are fed (report 3.5).

Attraction and repulsion follow Choset et al., *Principles of Robot Motion*
(MIT Press, 2005), ch. 4.1, as quoted in report 3.5:

    U_att(q) = 1/2 zeta d^2                     for d <= d*
             = d* zeta d - 1/2 zeta d*^2        for d >  d*
    U_rep(q) = 1/2 eta (1/D(q) - 1/Q*)^2        for D <= Q*, else 0

d is the distance to the goal, D(q) the distance to one obstacle; several
obstacles add up (Choset's sum over obstacles). D here is a clearance: the
gap between the queued carrier's disc and the obstacle, so a carrier-sized
obstacle (another carrier, a path, a queue point, an entry pose) is 2 r closer
than its centre. Everything is vectorised: points come as (M, 2) arrays.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from spice.floor import WorkstationGeometry
from spice.floor.workstation_geometry import GANTRY_LENGTH

__all__ = [
    "CONTACT",
    "attractive",
    "footprint_distances",
    "inverse_length2",
    "point_distances",
    "repulsive",
    "segment_distances",
]

FloatArray = npt.NDArray[np.float64]

#: Below this clearance (1 cm) U_rep continues as a straight line with the slope it has
#: there: finite, so only the static validity mask makes a cell unusable, and still rising
#: with the overlap, so a point a carrier or path runs over has a way out (a flat top would
#: trap it: every cell within two carrier radii would cost the same).
CONTACT = 0.01


def attractive(d: npt.ArrayLike, zeta: float, d_star: float) -> FloatArray:
    """Choset's U_att at distances `d` from the goal: quadratic within d*, conic beyond."""
    dist = np.asarray(d, dtype=np.float64)
    quadratic = 0.5 * zeta * dist**2
    conic = d_star * zeta * dist - 0.5 * zeta * d_star**2
    return np.asarray(np.where(dist <= d_star, quadratic, conic))


def repulsive(clearance: npt.ArrayLike, eta: float, q_star: float) -> FloatArray:
    """Choset's U_rep at clearances D from one obstacle: 0 beyond Q*, rising as D falls.

    Below CONTACT it goes on rising linearly (see there), also through negative
    clearances (overlaps), so it is finite and strictly decreasing up to Q*.
    """
    gap = np.asarray(clearance, dtype=np.float64)
    # Beyond Q*, 1/D - 1/Q* is negative: clamping it at 0 is the "else 0" of the formula.
    inverse = np.maximum(1.0 / np.maximum(gap, CONTACT) - 1.0 / q_star, 0.0)
    value = (0.5 * eta) * inverse * inverse
    if gap.size and gap.min() < CONTACT:
        slope = eta * (1.0 / CONTACT - 1.0 / q_star) / CONTACT**2  # -dU/dD at CONTACT
        value = value + slope * np.maximum(CONTACT - gap, 0.0)
    return np.asarray(value)


def point_distances(cells: FloatArray, points: FloatArray) -> FloatArray:
    """(M, K) distances from each of M cells to each of K points, both (n, 2)."""
    dx = cells[:, 0:1] - points[:, 0]
    dy = cells[:, 1:2] - points[:, 1]
    return np.asarray(np.sqrt(dx * dx + dy * dy))


def inverse_length2(ux: FloatArray, uy: FloatArray) -> FloatArray:
    """1 / |u|^2 of each segment direction (ux, uy), 0 for a zero-length segment."""
    length2 = ux * ux + uy * uy
    return np.divide(1.0, length2, out=np.zeros_like(length2), where=length2 > 0)


def segment_distances(
    px: FloatArray,
    py: FloatArray,
    ax: FloatArray,
    ay: FloatArray,
    ux: FloatArray,
    uy: FloatArray,
    inverse: FloatArray,
) -> FloatArray:
    """Distance from each point (px, py) to the segment from (ax, ay) along (ux, uy).

    All 1-D of one length, pair by pair; `inverse` is `inverse_length2(ux, uy)`.
    """
    dx, dy = px - ax, py - ay
    # The projection's parameter on the segment, clamped to it; 0 where it has no length.
    t = (dx * ux + dy * uy) * inverse
    np.clip(t, 0.0, 1.0, out=t)
    dx -= t * ux
    dy -= t * uy
    return np.asarray(np.sqrt(dx * dx + dy * dy))


def footprint_distances(x: FloatArray, y: FloatArray, geometry: WorkstationGeometry) -> FloatArray:
    """Distance from each point (x, y) to the workstation's 1 m footprint square; 0 inside.

    The vectorised form of `spice.floor.footprint_clearance`.
    """
    centre = geometry.processing
    c, s = np.cos(centre.theta), np.sin(centre.theta)
    dx, dy = x - centre.x, y - centre.y
    half = GANTRY_LENGTH / 2
    along = np.maximum(np.abs(c * dx + s * dy) - half, 0.0)
    across = np.maximum(np.abs(-s * dx + c * dy) - half, 0.0)
    return np.asarray(np.hypot(along, across))
