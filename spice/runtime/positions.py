"""Where the carriers are: one fold that several components share."""

from __future__ import annotations

from spice.events import CarrierJoined, Event, Pose
from spice.runtime.component import Component, applies

__all__ = ["TracksPositions"]


class TracksPositions(Component):
    """A component that knows every carrier's latest position, `xy[carrier]`.

    From `CarrierJoined` (where it was switched on) and every `Pose` after.
    """

    def __init__(self) -> None:
        self.xy: dict[str, tuple[float, float]] = {}

    @applies(CarrierJoined)
    def _track_joined(self, event: Event) -> None:
        assert isinstance(event, CarrierJoined)
        self.xy[event.carrier] = (event.x, event.y)

    @applies(Pose)
    def _track_pose(self, event: Pose) -> None:
        # Typed as what the loop delivers instead of asserted: the most frequent event.
        self.xy[event.carrier] = (event.x, event.y)
