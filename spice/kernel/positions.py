"""Where the carriers are: one fold that several components share."""

from __future__ import annotations

from spice.events import CarrierJoined, Pose
from spice.kernel.component import Component, applies
from spice.sim.localisation import Localiser

__all__ = ["TracksPositions"]


class TracksPositions(Component):
    """A component that knows every carrier's latest position, `xy[carrier]`.

    From `CarrierJoined` (where it was switched on) and every `Pose` after.
    The Pose applier only overwrites its carrier's position, and no applier
    reads one (a decision that needs it reads it when it reacts or ticks), so
    it is `latest_wins`: a replay in segments folds the history without the
    poses a later one overwrites (`spice.runtime.history`).
    """

    def __init__(self, seen: Localiser | None = None) -> None:
        """`seen`: the localisation error the control system sees in the poses (the lab
        profile's drift and jumps); without it, the poses as they are."""
        self.xy: dict[str, tuple[float, float]] = {}
        self.seen = seen

    @applies
    def _track_joined(self, event: CarrierJoined) -> None:
        self.xy[event.carrier] = (event.x, event.y)

    @applies(latest_wins=True)
    def _track_pose(self, event: Pose) -> None:
        if self.seen is None:
            self.xy[event.carrier] = (event.x, event.y)
        else:
            self.xy[event.carrier] = self.seen.seen(event.carrier, event.x, event.y, event.t_ns)
