"""`RunConfig`: everything that decides a simulated run, in a module that imports little.

Importing the simulation pulls in the whole live system (scipy among it); a
campaign plan, the importer or the command line only need the config.
"""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass

from spice.errors import UsageError
from spice.runtime.choices import ALLOCATORS, QUEUES, SCHEMES, STRATEGIES

__all__ = ["RunConfig"]


@dataclass(frozen=True)
class RunConfig:
    """Everything that decides a simulated run; the same config gives the same log."""

    scenario: str = "lab"
    strategy: str = "stap"
    queues: str = ""
    """`static` or `dynamic` queue points; empty: the strategy's (dynamic only for fpsp-dq)."""
    allocator: str = "nearest"
    priority: str = "fixed"
    """FPSP's priority scheme: `fixed` (by id, the report's), `shortest-remaining` or
    `promote-on-fail` (report 4.4.4: both oscillated; here to compare)."""
    carriers: int | None = None
    duration_s: float = 600.0
    seed: int = 1
    period_ms: int = 100

    def __post_init__(self) -> None:
        if not self.queues:
            queues = "dynamic" if self.strategy == "fpsp-dq" else "static"
            object.__setattr__(self, "queues", queues)

    def check(self) -> None:
        """Raise UsageError for values no run can have."""
        if self.strategy not in STRATEGIES:
            raise UsageError(
                f"--strategy {self.strategy!r}: expected one of {', '.join(STRATEGIES)} "
                "(stap: space-time A*; fpsp-sq, fpsp-dq: prioritised A*, static or dynamic queues)"
            )
        if self.queues not in QUEUES:
            raise UsageError(f"--queues {self.queues!r}: expected one of {', '.join(QUEUES)}")
        wanted = "dynamic" if self.strategy == "fpsp-dq" else "static"
        if self.queues != wanted:
            raise UsageError(
                f"--queues {self.queues!r} with --strategy {self.strategy}: that strategy has "
                f"{wanted} queue points (fpsp-dq is FPSP with dynamic ones)"
            )
        if self.allocator not in ALLOCATORS:
            raise UsageError(
                f"--allocator {self.allocator!r}: expected one of {', '.join(ALLOCATORS)}"
            )
        if self.priority not in SCHEMES:
            raise UsageError(f"--priority {self.priority!r}: expected one of {', '.join(SCHEMES)}")
        if self.carriers is not None and self.carriers < 1:
            raise UsageError(f"--carriers {self.carriers}: expected at least 1 carrier")
        if not self.duration_s > 0:
            raise UsageError(f"--duration {self.duration_s}: expected a positive number of seconds")
        if self.seed < 0:
            raise UsageError(f"--seed {self.seed}: expected a seed of 0 or more")
        if not 10 <= self.period_ms <= 1000:
            raise UsageError(f"period {self.period_ms} ms: expected 10 to 1000 ms")

    def canonical(self) -> str:
        """The config as canonical JSON (sorted keys, compact)."""
        return json.dumps(dataclasses.asdict(self), sort_keys=True, separators=(",", ":"))
