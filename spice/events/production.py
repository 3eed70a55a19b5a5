"""Events about products and the tasks that make them."""

from __future__ import annotations

from typing import ClassVar

from spice.events._base import Event, NonNegInt

__all__ = ["TaskAssigned", "TaskCompleted"]


class TaskAssigned(Event, frozen=True, kw_only=True):
    """The task allocator gave a carrier a product to make (a decision)."""

    topic: ClassVar[str] = "/production/task_assigned"

    carrier: str
    task_id: NonNegInt
    variant: str


class TaskCompleted(Event, frozen=True, kw_only=True):
    """A carrier finished the last step of its product (a decision)."""

    topic: ClassVar[str] = "/production/task_completed"

    carrier: str
    task_id: NonNegInt
    variant: str
