"""The closed sets of names: complete for what runs emit, and checked where logs are read."""

from __future__ import annotations

from pathlib import Path

import pytest

from spice.errors import LogError
from spice.events import CarrierArrived, FaultInjected, GoalSet, StateChanged
from spice.events.kinds import (
    ARRIVAL_POSES,
    CARRIER_STATES,
    FAULT_KINDS,
    GOAL_PURPOSES,
    STATION_STATES,
    carrier_state,
    goal_purpose,
    station_state,
)
from spice.kernel.config import RunConfig
from spice.runtime.recording import load_recording
from spice.runtime.simulation import simulate


def test_a_name_becomes_its_typed_value_and_another_is_refused() -> None:
    assert carrier_state("ENQUEUED") == "ENQUEUED" and station_state("PROCESSING") == "PROCESSING"
    assert goal_purpose("park") == "park"
    with pytest.raises(LogError, match="'ENQUEUD' is not a carrier state; expected one of STARTUP"):
        carrier_state("ENQUEUD")
    with pytest.raises(LogError, match="is not a goal purpose"):
        goal_purpose("parking")


def test_every_name_a_run_emits_is_in_its_set(tmp_path: Path) -> None:
    """An FPSP run with rescues: states of both machines, every purpose, the lifts."""
    path = tmp_path / "run.mcap"
    simulate(RunConfig(strategy="fpsp-sq", carriers=5, duration_s=240.0, seed=3), path)
    events = load_recording(path).events
    states = {s for e in events if isinstance(e, StateChanged) for s in (e.old, e.new)}
    assert states <= set(CARRIER_STATES) | set(STATION_STATES)
    assert {"ENQUEUED", "PROCESSING", "ROBOT_ENTERING"} <= states
    assert {e.purpose for e in events if isinstance(e, GoalSet)} == set(GOAL_PURPOSES)
    assert {e.at for e in events if isinstance(e, CarrierArrived)} == set(ARRIVAL_POSES)
    assert {e.kind for e in events if isinstance(e, FaultInjected)} <= set(FAULT_KINDS)
