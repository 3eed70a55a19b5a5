"""`metrics`, `state` and `replay` give what `spice metrics`, `spice state` and `spice replay`
print, and refuse what those commands refuse."""

from __future__ import annotations

import json
import math

import pytest

import spice
from spice.cli import main
from spice.errors import UsageError
from spice.notebook import ReplayCheck
from tests.notebook.conftest import Made


def _printed(capsys: pytest.CaptureFixture[str], *args: str) -> str:
    assert main(list(args)) == 0
    return capsys.readouterr().out


@pytest.mark.parametrize(("last_s", "option"), [(600.0, "600"), (0, "0"), (30.0, "30")])
def test_metrics_are_what_spice_metrics_json_prints(
    made: Made, capsys: pytest.CaptureFixture[str], last_s: float, option: str
) -> None:
    printed = json.loads(_printed(capsys, "metrics", str(made.run), "--json", "--last", option))
    assert spice.open(made.run).metrics(last_s) == printed


def test_the_default_window_is_the_command_s(
    made: Made, capsys: pytest.CaptureFixture[str]
) -> None:
    metrics = spice.open(made.run).metrics()
    assert metrics == json.loads(_printed(capsys, "metrics", str(made.run), "--json"))
    assert metrics == spice.open(made.run).metrics(None)  # a run shorter than 600 s
    short = spice.open(made.run).metrics(30.0)
    assert short["window_s"][1] - short["window_s"][0] == pytest.approx(30.0)
    assert metrics["tasks_completed"] >= 1 and "errors_by_category" in metrics


def test_a_log_without_a_scenario_has_no_error_categories(made: Made) -> None:
    metrics = spice.open(made.foxglove).metrics()
    assert "errors_by_category" not in metrics and metrics["tasks_completed"] == 0


@pytest.mark.parametrize("last_s", [-1.0, math.nan])
def test_a_negative_window_is_refused(made: Made, last_s: float) -> None:
    with pytest.raises(UsageError, match=r"last_s=.*expected seconds of 0 or more"):
        spice.open(made.run).metrics(last_s)


@pytest.mark.parametrize("at_s", [0.0, 30.0, 45.25])
def test_state_is_what_spice_state_json_prints(
    made: Made, capsys: pytest.CaptureFixture[str], at_s: float
) -> None:
    printed = json.loads(_printed(capsys, "state", str(made.run), "--at", str(at_s), "--json"))
    state = spice.open(made.run).state(at_s)
    assert state == printed
    assert state["t_s"] == at_s and state["run_id"] == "lab-stap-3-s1-d60"
    assert set(state["carriers"]) <= {"polybot01", "polybot02", "polybot03"}
    assert len(state["workstations"]) == 4


def test_the_state_follows_the_run(made: Made) -> None:
    run = spice.open(made.run)
    assert list(run.state(0.0)["carriers"]) == ["polybot01"]  # the first to be switched on
    later = run.state(30.0)["carriers"]
    assert sorted(later) == ["polybot01", "polybot02", "polybot03"]
    poses = run.events("/fleet/pose", until_s=30.0 + 1e-9)
    last = poses[poses.carrier == "polybot02"].iloc[-1]
    assert later["polybot02"]["pose"] == {"x": last.x, "y": last.y, "theta": last.theta}


def test_state_at_the_end_of_the_run(made: Made) -> None:
    run = spice.open(made.run)
    assert run.state(run.end_s)["run_id"] == run.metadata.run_id


@pytest.mark.parametrize("offset", [-1.0, 0.5, math.nan])
def test_a_time_outside_the_run_is_refused(made: Made, offset: float) -> None:
    run = spice.open(made.run)
    at = offset if offset < 0 or math.isnan(offset) else run.end_s + offset
    with pytest.raises(UsageError) as caught:
        run.state(at)
    assert str(caught.value) == (
        f"{made.run}: at_s={at!r}: expected a time between 0 and {run.end_s:.1f} s"
    )


def test_replay_checks_the_run_as_spice_replay_does(
    made: Made, capsys: pytest.CaptureFixture[str]
) -> None:
    printed = _printed(capsys, "replay", str(made.run), "-j", "1")
    check = spice.open(made.run).replay()
    assert isinstance(check, ReplayCheck)
    assert check.ok and check.complete and check.divergence is None and check.scope == "all"
    assert f"decision digest {check.digest}" in printed
    assert f": {check.events} events checked ({check.decisions} decisions)" in printed
    topics = spice.open(made.run).topics
    assert check.events == sum(n for t, n in topics.items() if not t.startswith("/scene/"))


def test_a_control_replay_in_segments_has_the_same_digest(made: Made) -> None:
    run = spice.open(made.run)
    control = run.replay("control", jobs=2)
    assert control.ok and control.scope == "control"
    assert control.digest == run.replay().digest


def test_a_tampered_run_diverges_without_raising(
    made: Made, capsys: pytest.CaptureFixture[str]
) -> None:
    check = spice.open(made.tampered).replay()
    assert not check.ok and check.digest is None
    assert check.divergence is not None and check.divergence.startswith("diverges at event ")
    assert "Pose from 'sim' on /fleet/pose" in check.divergence
    assert main(["replay", str(made.tampered), "-j", "1"]) == 1
    assert capsys.readouterr().err.strip() == f"spice: {made.tampered}: {check.divergence}"


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [({"scope": "every"}, "scope='every': expected one of all, control"),
     ({"jobs": 0}, "jobs=0: expected a number of processes, 1 or more")],
)  # fmt: skip
def test_replay_refuses_bad_options(made: Made, kwargs: dict[str, object], message: str) -> None:
    with pytest.raises(UsageError, match=message):
        spice.open(made.run).replay(**kwargs)  # type: ignore[arg-type]
