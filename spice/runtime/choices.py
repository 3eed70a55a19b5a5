"""The names a run can be configured with, in a module that imports nothing.

The command line lists these in its help before any command runs, so they
live apart from the heavy modules that implement them (which import them
from here: one definition each).
"""

from __future__ import annotations

__all__ = ["ALLOCATORS", "QUEUES", "SCHEMES", "SCOPES", "STRATEGIES"]

#: Traffic strategies of the report: STAP, and FPSP with static or dynamic queue points.
STRATEGIES = ("stap", "fpsp-sq", "fpsp-dq")
#: Queue point strategies (report 4.5).
QUEUES = ("static", "dynamic")
#: Workstation allocators: the report's nearest, and one that weighs the queue.
ALLOCATORS = ("nearest", "shortest-wait")
#: FPSP's priority schemes (report 4.4.4): by id, shortest remaining path, promote on failure.
SCHEMES = ("fixed", "shortest-remaining", "promote-on-fail")
#: What a replay re-derives: everything, or the control system against the recorded plant.
SCOPES = ("all", "control")
