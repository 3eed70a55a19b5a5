"""Faults scheduled in a scenario file: parsed, checked, injected as inputs, replayed."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from spice.errors import ConfigError
from spice.events import AgentLost, CarrierJoined, FaultInjected
from spice.kernel.config import RunConfig
from spice.runtime.recording import load_recording
from spice.runtime.replan import replan
from spice.runtime.replay import replay
from spice.runtime.simulation import simulate
from spice.scenario import Fault, load_scenario

_S = 1_000_000_000
_LAB = Path(load_scenario("lab").source)


def _scenario(tmp_path: Path, faults: str) -> Path:
    """The shipped lab with `faults` (TOML) appended, its floor path made absolute."""
    text = _LAB.read_text(encoding="utf-8")
    floor = (_LAB.parent / "../maps/a4_lab.yaml").resolve()
    text = text.replace('floor = "../maps/a4_lab.yaml"', f'floor = "{floor.as_posix()}"')
    path = tmp_path / "lab_faults.toml"
    path.write_text(text + "\n" + faults, encoding="utf-8")
    return path


_TWO = """
[[faults]]
carrier = "polybot02"
at_s = 30.0
kind = "disconnect"
for_s = 8.0

[[faults]]
carrier = "polybot03"
at_s = 60.05
kind = "disconnect"

[[faults]]
carrier = "polybot03"
at_s = 75.0
kind = "reconnect"
"""


def test_faults_are_read_in_file_order(tmp_path: Path) -> None:
    scenario = load_scenario(_scenario(tmp_path, _TWO))
    assert scenario.faults == (
        Fault("polybot02", 30.0, "disconnect", 8.0),
        Fault("polybot03", 60.05, "disconnect"),
        Fault("polybot03", 75.0, "reconnect"),
    )


@pytest.mark.parametrize(
    ("fault", "message"),
    [
        ('carrier = "polybot09"\nat_s = 1\nkind = "disconnect"', "faults[0].carrier: 'polybot09'"),
        ('carrier = "polybot01"\nat_s = 1\nkind = "stall"', "faults[0].kind: 'stall' is not"),
        ('carrier = "polybot01"\nat_s = -1\nkind = "disconnect"', "faults[0].at_s: -1 s is before"),
        ('carrier = "polybot01"\nat_s = 1\nkind = "reconnect"\nfor_s = 3', "faults[0].for_s"),
        ('carrier = "polybot01"\nat_s = 1\nkind = "disconnect"\nfor_s = 0', "faults[0].for_s: 0"),
        ('carrier = "polybot01"\nkind = "disconnect"', "faults[0].at_s: is missing"),
        ('carrier = "polybot01"\nat_s = 1\nkind = "disconnect"\nwhen = 2', "faults[0].when"),
    ],
)
def test_a_bad_fault_is_one_line_naming_the_file_and_field(
    tmp_path: Path, fault: str, message: str
) -> None:
    path = _scenario(tmp_path, "[[faults]]\n" + fault + "\n")
    with pytest.raises(ConfigError) as caught:
        load_scenario(path)
    text = str(caught.value)
    assert text.startswith("lab_faults.toml: ") and message in text and "\n" not in text


def test_a_fault_the_run_cannot_have_is_refused_before_it_starts(tmp_path: Path) -> None:
    path = _scenario(tmp_path, _TWO)
    with pytest.raises(ConfigError, match=r"faults\[1\]\.carrier: 'polybot03' is not one of"):
        simulate(RunConfig(scenario=str(path), carriers=2, duration_s=120), tmp_path / "a.mcap")
    with pytest.raises(ConfigError, match=r"faults\[2\]\.at_s: 75 s is not before the run's end"):
        simulate(RunConfig(scenario=str(path), carriers=3, duration_s=70), tmp_path / "b.mcap")
    assert not (tmp_path / "a.mcap").exists() and not (tmp_path / "b.mcap").exists()


@pytest.fixture(scope="module")
def faulty_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    tmp = tmp_path_factory.mktemp("faults")
    config = RunConfig(scenario=str(_scenario(tmp, _TWO)), carriers=3, duration_s=120, seed=2)
    out = tmp / "run.mcap"
    simulate(config, out)
    return out


def test_faults_are_injected_at_the_first_period_after_their_time(faulty_run: Path) -> None:
    events = load_recording(faulty_run).events
    start = max(e.t_ns for e in events if isinstance(e, CarrierJoined))  # the protocol's start
    faults = [e for e in events if isinstance(e, FaultInjected) and e.source == "faults"]
    period = 100_000_000
    due = [(30.0, "polybot02", "disconnect"), (38.0, "polybot02", "reconnect"),
           (60.05, "polybot03", "disconnect"), (75.0, "polybot03", "reconnect")]  # fmt: skip
    assert [(f.target, f.kind) for f in faults] == [(c, k) for _, c, k in due]
    for fault, (at_s, _, _) in zip(faults, due, strict=True):
        at = start + round(at_s * _S)
        assert fault.t_ns == -(-at // period) * period
    # polybot03 is silent 15 s, more than the swarm manager's 10 s: it is lost.
    lost = [e.agent for e in events if isinstance(e, AgentLost)]
    assert "polybot03" in lost


def test_a_run_with_faults_replays_and_a_counterfactual_keeps_them(
    faulty_run: Path, tmp_path: Path
) -> None:
    recording = load_recording(faulty_run)
    for scope in ("all", "control"):
        assert replay(recording, scope).digest == recording.digest
    other = tmp_path / "fpsp.mcap"
    replan(recording, other, swap={"strategy": "fpsp-sq"})

    def injected(path: Path) -> list[tuple[int, str, str]]:
        return [
            (e.t_ns, e.target, e.kind)
            for e in load_recording(path).events
            if isinstance(e, FaultInjected) and e.source == "faults"
        ]

    assert injected(other) == injected(faulty_run) and len(injected(other)) == 4


def test_spice_run_with_a_bad_fault_exits_2_with_one_line(tmp_path: Path) -> None:
    path = _scenario(tmp_path, '[[faults]]\ncarrier = "polybot01"\nat_s = 1\nkind = "stall"\n')
    out = tmp_path / "run.mcap"
    done = subprocess.run(
        [sys.executable, "-m", "spice", "run", "--scenario", str(path), "-o", str(out)],
        capture_output=True,
        text=True,
        check=False,
    )
    assert done.returncode == 2
    assert done.stderr.strip().count("\n") == 0 and "faults[0].kind" in done.stderr
    assert "Traceback" not in done.stderr and not out.exists()


def test_stap_goes_on_without_a_carrier_lost_on_its_way(tmp_path: Path) -> None:
    from spice.events import StepAdvanced

    # polybot03 goes silent at 40.3 s and never comes back. Lost mid-plan, it stood short of
    # its cell; STAP's steps waited for it for ever before they left it out.
    lost = '[[faults]]\ncarrier = "polybot03"\nat_s = 40.3\nkind = "disconnect"\n'
    config = RunConfig(scenario=str(_scenario(tmp_path, lost)), duration_s=140.0, seed=1)
    out = tmp_path / "run.mcap"
    simulate(config, out)
    events = load_recording(out).events
    gone = next(e for e in events if isinstance(e, AgentLost) and e.agent == "polybot03")
    steps = [e.t_ns for e in events if isinstance(e, StepAdvanced)]
    after = [t for t in steps if t > gone.t_ns]
    assert len(after) > 20  # the others went on stepping
    assert replay(out).complete
