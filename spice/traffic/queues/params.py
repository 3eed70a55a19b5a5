"""Gains and thresholds of the dynamic queue points (report 3.5 and 4.5.2).

A scenario sets them in its free-form params table; every key is optional::

    [params.dynamic_queues]
    wall_repulsion = 0.1
    max_speed = 0.33

The gains keep the original implementation's declared defaults (its node
parameters `work_cell_rep_slope` 0.05, `carrier_bot_rep_slope` 0.1,
`wall_rep_slope` 0.1, `plan_rep_slope` 0.1, `queue_rep_slope` 0.1,
`work_cell_att_slope` 0.05, `q_max_vel` 0.33 m/s); its lab runs used other
values on Nav2's 0..255 cost scale, which do not carry over. The report's text gives
0.5 m/s for the queue points' maximum velocity (4.5.2); 0.33 m/s is the
original's default and is kept, since a carrier following its point must keep
up. The thresholds d* and Q* are ours (the report gives no values), see the
field docs; like the gains, Q* is set per repulsor type (Choset's Q*_i per
obstacle). All distances the potentials see are clearances between the
queued carrier's disc and the obstacle, so Q* reads as free space left over.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, fields
from typing import Any

from spice.errors import ConfigError
from spice.floor import CARRIER_RADIUS, MIN_QUEUE_GAP

__all__ = ["PARAMS_TABLE", "QueueFieldParams"]

#: Where the parameters live in a scenario: `[params.dynamic_queues]`.
PARAMS_TABLE = "dynamic_queues"

_KINDS = ("workstation", "carrier", "wall", "path", "queue")
# Parameters that must be strictly positive; every other one may be 0 (switched off).
_POSITIVE = frozenset(
    {"max_speed", "goal_threshold", "resolution", *(f"{kind}_influence" for kind in _KINDS)}
)


@dataclass(frozen=True, slots=True)
class QueueFieldParams:
    """The potential field's gains (eta per repulsor type, zeta), thresholds and speed."""

    workstation_repulsion: float = 0.05
    """eta of every workstation's footprint, entry and exit, its own included (report 3.5)."""
    carrier_repulsion: float = 0.1
    """eta of each carrier not headed to this workstation."""
    wall_repulsion: float = 0.1
    """eta of the map's obstacles (walls, furniture, unknown space)."""
    path_repulsion: float = 0.1
    """eta of each carrier's planned path (a polyline)."""
    queue_repulsion: float = 0.1
    """eta of each other queue point, so a workstation's points spread out."""
    entry_attraction: float = 0.05
    """zeta of the attraction to the workstation's entry (Choset's U_att)."""
    max_speed: float = 0.33
    """m/s a queue point may move (original default; the report's text says 0.5)."""
    goal_threshold: float = 1.0
    """d*, m: U_att is quadratic within it and conic beyond. The static queue points lie
    0.76 to 1.33 m from their entry, so the points settle in the quadratic part, where
    the pull fades near the goal; one pushed far away by paths comes back under a
    bounded pull (zeta d*) instead of one growing with the distance."""
    workstation_influence: float = 0.5
    """Q* of workstations, m of clearance: keeps settled points 0.6 m and more off the
    lethal footprints (the static ones keep 0.25 m) and a carrier's width clear of
    entries and exits; report 5.3 found dynamic points placed too close to workstations
    getting carriers stuck."""
    carrier_influence: float = 0.3
    """Q* of carriers: 0.3 m of free space between a passing carrier and a queued one,
    a little more than the 0.25 m lethal disc FPSP puts around other carriers (issue 4)."""
    wall_influence: float = 0.15
    """Q* of walls: small, as nobody needs to pass between a queued carrier and a wall;
    a larger one turns the gaps between the lab's posts into pockets that trap points."""
    path_influence: float = 0.3
    """Q* of paths: a carrier on the path passes a queued one with 0.3 m to spare,
    nearly FPSP's 0.35 m margin around higher-priority plans (issue 4)."""
    queue_influence: float = 0.3
    """Q* of other queue points: they repel up to 0.74 m between centres, a little more
    than the static points' 0.6 m spacing (report 3.5)."""
    resolution: float = 0.05
    """m per cell of the field: the map's own; each update only evaluates the few cells a
    point can reach, so nothing needs a coarser grid."""
    carrier_radius: float = CARRIER_RADIUS
    """m, the PolyBot radius (report 4.3): a queued carrier must fit in a valid cell."""
    min_gap: float = MIN_QUEUE_GAP
    """m, least distance kept between two queue points (two carriers and some slack)."""

    def __post_init__(self) -> None:
        for spec in fields(self):
            value = getattr(self, spec.name)
            _check(spec.name, value)
            object.__setattr__(self, spec.name, float(value))  # 1 from TOML means 1.0

    @classmethod
    def from_params(cls, mapping: Mapping[str, Any]) -> QueueFieldParams:
        """Parameters from a scenario's params table, e.g. `scenario.params`.

        Reads its `dynamic_queues` table (absent: all defaults). Unknown keys,
        values that are not finite numbers and negative (or, for speed,
        thresholds and resolution, zero) values raise a one-line ConfigError.
        """
        table = mapping.get(PARAMS_TABLE, {})
        if not isinstance(table, Mapping):
            raise ConfigError(f"params.{PARAMS_TABLE}: {table!r} is not a table.")
        known = [spec.name for spec in fields(cls)]
        for key in table:
            if key not in known:
                expected = ", ".join(sorted(known))
                raise ConfigError(
                    f"params.{PARAMS_TABLE}.{key}: is not a known key (expected one of {expected})."
                )
        return cls(**{key: table[key] for key in known if key in table})


def _check(key: str, value: object) -> None:
    """Raise ConfigError unless `value` is a finite number allowed for `key`."""
    at = f"params.{PARAMS_TABLE}.{key}"
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ConfigError(f"{at}: {value!r} is not a number.")
    if not math.isfinite(value):
        raise ConfigError(f"{at}: {value!r} is not a finite number.")
    if value < 0:
        raise ConfigError(f"{at}: {value} is negative (it must be 0 or more).")
    if value == 0 and key in _POSITIVE:
        raise ConfigError(f"{at}: {value} must be more than 0.")
