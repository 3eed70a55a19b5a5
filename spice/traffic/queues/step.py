"""One update of queue points on their fields: the search of report 4.5.2.

`advance` moves a batch of points, each on the field of its group (its
workstation), in the order given. A point may go to any valid cell centre
within max_speed x dt of it and takes the cheapest (ties: lowest row, then
column, the first minimum in row-major order). What it costs there is the
static potential of its field, the repulsion of carriers and paths not
headed to its group, and the repulsion of every other queue point where that
point is now: fixed points, points still to move, or the cell a point has
just moved to. The search itself runs compiled (`kernel.advance_points`);
this module turns the fields, params and traffic into its arrays.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
import numpy.typing as npt

from spice.floor import RasterFrame
from spice.traffic.queues.params import QueueFieldParams
from spice.traffic.queues.potentials import CONTACT
from spice.traffic.queues.traffic import Traffic

__all__ = ["advance"]

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int64]


def advance(
    statics: FloatArray,
    frame: RasterFrame,
    params: QueueFieldParams,
    xy: FloatArray,
    group: IntArray,
    fixed: FloatArray,
    traffic: Traffic,
    reach: float,
) -> FloatArray:
    """The new positions (N, 2) of the points `xy` (N, 2), moving in that order.

    `statics` is (G, H, W): the static potential of each group's field, all on
    `frame`; `group[n]` is point n's field, the points of a group contiguous;
    `fixed` are queue points that stay put (K, 2) but still repel; `traffic`
    tags each carrier and path with the group it is headed to (-1: none). A
    point that reaches no allowed cell stays.
    """
    height, width = statics.shape[1:]
    # A cell centre within R cells of a point lies less than R + 1/2 columns (rows) from
    # the point's own cell, wherever in that cell the point is; and no farther than the
    # grid is wide, so a long dt does not build a huge stencil.
    k = math.ceil(reach / frame.resolution + 0.5) - 1
    k = min(max(k, 0), max(height, width))
    from spice.traffic.queues.kernel import advance_points  # numba loads only when used

    ox, oy, yaw = frame.origin
    placement = np.array([ox, oy, math.cos(yaw), math.sin(yaw), frame.resolution])
    return np.asarray(
        advance_points(
            np.ascontiguousarray(statics, dtype=np.float64),
            placement,
            np.ascontiguousarray(xy, dtype=np.float64).reshape(-1, 2),
            np.ascontiguousarray(group, dtype=np.int64),
            np.ascontiguousarray(fixed, dtype=np.float64).reshape(-1, 2),
            np.ascontiguousarray(traffic.carriers, dtype=np.float64).reshape(-1, 2),
            np.ascontiguousarray(traffic.carrier_group, dtype=np.int64),
            np.ascontiguousarray(traffic.segments, dtype=np.float64),
            np.ascontiguousarray(traffic.owner, dtype=np.int64),
            np.ascontiguousarray(traffic.segment_group, dtype=np.int64),
            np.ascontiguousarray(traffic.box, dtype=np.float64),
            _potential(params, reach, frame.resolution),
            k,
        )
    )


@lru_cache(maxsize=16)
def _potential(params: QueueFieldParams, reach: float, resolution: float) -> FloatArray:
    """The kernel's constants, each worked out as `potentials` and `traffic` work it out
    (read-only, kept: a run asks for the same few)."""
    body = 2 * params.carrier_radius
    terms = [
        (reach / resolution) ** 2 + 1e-9,
        body,
        reach + params.path_influence + 2 * params.carrier_radius,
        params.min_gap,
        CONTACT,
    ]
    for eta, q_star, switch in (
        (params.carrier_repulsion, params.carrier_influence, True),
        (params.path_repulsion, params.path_influence, True),
        (params.queue_repulsion, params.queue_influence, False),
    ):
        terms += [0.5 * eta, 1.0 / q_star, eta * (1.0 / CONTACT - 1.0 / q_star) / CONTACT**2]
        if switch:
            terms.append(1.0 if eta else 0.0)
    out = np.array(terms, dtype=np.float64)
    out.flags.writeable = False
    return out
