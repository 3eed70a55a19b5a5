"""Pure building blocks of the diff-drive simulator (report, sections 4.1, 4.4.5 and 5.2.2).

`step` moves a carrier one tick with the PolyBot's limits (`kinematics`);
`track` is the STAP robot controller (`controller`); `NoiseSource` gives
seekable gaussian noise keyed by (seed, stream, tick) (`noise`); `contacts`
finds carriers and static obstacles in contact and decides which moves are
taken (`resolve`); `StaticWorld` precompiles the walls and workstation
footprints for the per-tick check (`world`). No I/O, no clock, no global random state: the Simulator
component calls these once per carrier and tick.
"""

from spice.sim.contacts import (
    Resolution,
    can_escape,
    carrier_pairs_in_contact,
    relative_speed,
    resolve,
)
from spice.sim.controller import STAP_CONTROLLER, ControllerParams, track
from spice.sim.errors import SimError
from spice.sim.kinematics import POLYBOT, BodyState, Limits, step, wrap_angle
from spice.sim.noise import NoiseSource, stream_id
from spice.sim.world import StaticWorld

__all__ = [
    "POLYBOT",
    "STAP_CONTROLLER",
    "BodyState",
    "ControllerParams",
    "Limits",
    "NoiseSource",
    "Resolution",
    "SimError",
    "StaticWorld",
    "can_escape",
    "carrier_pairs_in_contact",
    "relative_speed",
    "resolve",
    "step",
    "stream_id",
    "track",
    "wrap_angle",
]
