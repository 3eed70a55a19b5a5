"""The PolyBot stack's state names and robot types, mapped onto SPICE's own.

The carriers' state machine (report 3.3.1) reports `internal_state` strings
named differently from SPICE's (`spice.production.carrier`); the
workstations use the same names in both. A recorded name is matched
tolerantly: case does not matter, spaces and hyphens count as underscores,
anything before the name (a qualifier such as `State.` or `WC_`) and after it
(a workstation's extra text) is ignored; the longest name found wins. What
matches no name is kept as it was recorded (stripped), and the importer lists it.

| recorded (carrier) | SPICE |
|---|---|
| STARTUP | STARTUP |
| READY_FOR_JOB | READY_FOR_TASK |
| FIND_WORKCELL | FIND_WORKSTATION |
| MOVING | MOVING (SPICE has no such state; kept) |
| REGISTER_WORK | REGISTER_WORK |
| ENQUEUED | ENQUEUED |
| ENTER_WORKCELL | ENTER_WORKSTATION |
| READY_FOR_PROCESS (processing under way) | PROCESSING |
| PROCESS_DONE | PROCESS_DONE (SPICE goes straight to EXIT_WORKSTATION; kept) |
| EXIT_WORKCELL | EXIT_WORKSTATION |
| ERROR | ERROR |

SPICE's own carrier names are accepted as well (a bag SPICE exported). An
empty `internal_state` falls back to the coarse `RobotState.state` code.
"""

from __future__ import annotations

import re
from functools import cache

__all__ = ["CARRIER", "KINDS", "WORKSTATION_STATES", "kind_of", "state_name"]

CARRIER = "carrier"

#: `spice_msgs/msg/RobotType.type` -> the `Registered.kind` of the agent.
KINDS: dict[int, str] = {0: "back_cover", 1: "drill", 2: "fuses", 3: "lid", 4: "any", 5: CARRIER}

_CARRIER_NAMES: dict[str, str] = {
    "STARTUP": "STARTUP",
    "READY_FOR_JOB": "READY_FOR_TASK",
    "FIND_WORKCELL": "FIND_WORKSTATION",
    "MOVING": "MOVING",
    "REGISTER_WORK": "REGISTER_WORK",
    "ENQUEUED": "ENQUEUED",
    "ENTER_WORKCELL": "ENTER_WORKSTATION",
    "READY_FOR_PROCESS": "PROCESSING",
    "PROCESS_DONE": "PROCESS_DONE",
    "EXIT_WORKCELL": "EXIT_WORKSTATION",
    "ERROR": "ERROR",
    # SPICE's own names, as `spice export --rosbag2` or a newer stack may write them
    "READY_FOR_TASK": "READY_FOR_TASK",
    "FIND_WORKSTATION": "FIND_WORKSTATION",
    "ENTER_WORKSTATION": "ENTER_WORKSTATION",
    "EXIT_WORKSTATION": "EXIT_WORKSTATION",
    "PROCESSING": "PROCESSING",
}
WORKSTATION_STATES = ("STARTUP", "READY_FOR_ROBOT", "ROBOT_ENTERING", "PROCESSING", "ROBOT_EXITING")
_WORKSTATION_NAMES = {name: name for name in WORKSTATION_STATES}
#: Coarse `RobotState.state` codes, for an empty `internal_state`.
_CODES = {0: "READY_FOR_TASK", 2: "READY_FOR_ROBOT", 3: "STARTUP", 4: "ERROR"}


def kind_of(robot_type: int) -> str | None:
    """The agent kind of a `RobotType.type` code, or None for a code the stack did not have."""
    return KINDS.get(robot_type)


def state_name(internal: str, code: int, kind: str | None) -> tuple[str, bool]:
    """(SPICE's name for a recorded state, whether it matched a known name).

    `kind` chooses the names to match: a carrier's, a workstation's, or (None)
    both, the carrier's first.
    """
    text = internal.strip()
    if not text:
        coarse = _CODES.get(code)
        return (coarse, True) if coarse is not None else (f"STATE_{code}", False)
    found = _pattern(kind).search(re.sub(r"[\s\-]+", "_", text.upper()))
    if found is None:
        return text, False
    return _names(kind)[found.group(1)], True


def _names(kind: str | None) -> dict[str, str]:
    if kind == CARRIER:
        return _CARRIER_NAMES
    if kind is not None:
        return _WORKSTATION_NAMES
    return {**_WORKSTATION_NAMES, **_CARRIER_NAMES}


@cache
def _pattern(kind: str | None) -> re.Pattern[str]:
    names = sorted(_names(kind), key=lambda n: (-len(n), n))
    return re.compile(r"(?<![A-Z0-9])(" + "|".join(map(re.escape, names)) + ")")
