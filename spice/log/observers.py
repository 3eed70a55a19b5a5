"""More than one observer of a log: the writer has one slot, a group fills it with several."""

from __future__ import annotations

from spice.events import Event
from spice.log._types import LogObserver

__all__ = ["ObserverGroup", "observers"]


class ObserverGroup:
    """Observers that see every event in the order given, and finish in that order."""

    def __init__(self, members: tuple[LogObserver, ...]) -> None:
        self.members = members

    def observe(self, event: Event) -> None:
        """Show `event` to each member."""
        for member in self.members:
            member.observe(event)

    def finish(self) -> None:
        """Let each member finish, even when an earlier one fails (its error is raised)."""
        failure: BaseException | None = None
        for member in self.members:
            try:
                member.finish()
            except BaseException as err:  # raised below, after the others
                failure = failure or err
        if failure is not None:
            raise failure


def observers(*members: LogObserver | None) -> LogObserver | None:
    """What fills `LogWriter.observe` for `members` (Nones left out): None for none, the
    observer itself for one (so a single observer costs the writer no extra call), a
    group for more."""
    present = tuple(m for m in members if m is not None)
    if not present:
        return None
    if len(present) == 1:
        return present[0]
    return ObserverGroup(present)
