"""The result of `spice.analysis.compute_metrics` and its JSON form."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

__all__ = ["CarrierCounts", "Metrics"]


@dataclass(frozen=True, slots=True)
class CarrierCounts:
    """What one carrier did within the window (the counts behind the report's box plots)."""

    tasks_completed: int = 0
    cycles: int = 0
    """Exit arrivals paired with a call, as counted in `Metrics.mean_cycle_time_s`."""
    enqueued: int = 0
    """ENQUEUED intervals that ended in the window."""
    errors: int = 0
    contacts: int = 0
    """Contacts in which the carrier was `a` or `b`."""


@dataclass(frozen=True, slots=True)
class Metrics:
    """The five metrics of report 5.2.1, plus contacts, errors and tasks aborted, over one
    window of a run.

    Times are seconds of the run clock; a mean over nothing is None. The
    exact definitions are in the docstring of `spice.analysis.metrics`.
    """

    tasks_completed: int
    mean_task_time_s: float | None
    mean_cycle_time_s: float | None
    mean_occupancy_pct: float | None
    mean_enqueued_time_s: float | None
    contacts: int
    errors: int
    window_s: tuple[float, float]
    """[start, end] of the window, run time in seconds."""
    per_workstation: dict[str, float]
    """Occupancy in percent per workstation id, sorted by id; empty for a window of length 0."""
    per_carrier: dict[str, CarrierCounts]
    """Counts per carrier id, sorted by id."""
    tasks_aborted: int = 0
    """Tasks dropped in the window: by a carrier's ERROR or restart, or written off with a
    carrier the swarm manager lost."""

    def to_json(self) -> dict[str, Any]:
        """The JSON object of `spice metrics --json`: the eight metrics first, in this order.

        Then `window_s` and `per_workstation`; `per_carrier` stays in Python
        for now, so the JSON keeps the contract shared with the SQL version.
        """
        return {
            "tasks_completed": self.tasks_completed,
            "mean_task_time_s": self.mean_task_time_s,
            "mean_cycle_time_s": self.mean_cycle_time_s,
            "mean_occupancy_pct": self.mean_occupancy_pct,
            "mean_enqueued_time_s": self.mean_enqueued_time_s,
            "contacts": self.contacts,
            "errors": self.errors,
            "tasks_aborted": self.tasks_aborted,
            "window_s": list(self.window_s),
            "per_workstation": dict(self.per_workstation),
        }
