"""Where the carriers are: one fold that several components share."""

from __future__ import annotations

from spice.events import CarrierJoined, Pose
from spice.kernel.component import Component, applies

__all__ = ["TracksPositions"]


class TracksPositions(Component):
    """A component that knows every carrier's latest position, `xy[carrier]`.

    From `CarrierJoined` (where it was switched on) and every `Pose` after.
    The Pose applier only overwrites its carrier's position, and no applier
    reads one (a decision that needs it reads it when it reacts or ticks), so
    it is `latest_wins`: a replay in segments folds the history without the
    poses a later one overwrites (`spice.runtime.history`).
    """

    def __init__(self) -> None:
        self.xy: dict[str, tuple[float, float]] = {}

    @applies
    def _track_joined(self, event: CarrierJoined) -> None:
        self.xy[event.carrier] = (event.x, event.y)

    @applies(latest_wins=True)
    def _track_pose(self, event: Pose) -> None:
        self.xy[event.carrier] = (event.x, event.y)
