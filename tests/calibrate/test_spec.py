"""Calibration files: every field checked, a bad one a single line naming file and field."""

from __future__ import annotations

from pathlib import Path

import pytest

from spice.calibrate import load_calibration
from spice.cli import main
from spice.errors import ConfigError

ROOT = Path(__file__).resolve().parents[2]

GOOD = """
name = "t"
profile = "lab"
[campaign]
duration_s = 30
repetitions = 2
[campaign.factors]
strategy = ["fpsp-sq", "stap"]
carriers = [3]
[target]
reference = "paper"
[[parameter]]
key = "operator.notice_s"
low = 0.0
high = 30.0
"""


def write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "cal.toml"
    path.write_text(text, encoding="utf-8")
    return path


def test_the_shipped_calibration_reads_and_starts_at_the_lab_profile() -> None:
    cal = load_calibration(ROOT / "pipelines" / "calibrate-paper.toml")
    assert cal.reference == "paper" and cal.runs is None
    assert not set(cal.metrics) & {
        "mean_cycle_time_s",
        "mean_occupancy_pct",
        "mean_enqueued_time_s",
    }
    assert cal.start == [cal.profile.value(p.key) for p in cal.parameters]
    assert len(cal.plan.runs) == 3 * 3 * cal.campaign.repetitions
    assert cal.evaluations == max(5, cal.popsize * len(cal.parameters)) * (cal.maxiter + 1)


def test_a_good_file_reads(tmp_path: Path) -> None:
    cal = load_calibration(write(tmp_path, GOOD))
    assert [p.key for p in cal.parameters] == ["operator.notice_s"]
    assert cal.metrics == ("tasks_completed", "mean_task_time_s")
    assert cal.weights == {"errors": 1.0, "metrics": 1.0}


@pytest.mark.parametrize(
    ("old", "new", "field"),
    [
        ('key = "operator.notice_s"', 'key = "operator.nap_s"', "key 'operator.nap_s'"),
        ("high = 30.0", "high = 900.0", "operator.notice_s in [0, 900]"),
        ("high = 30.0", "high = -1.0", "operator.notice_s in [0, -1]"),
        ('reference = "paper"', 'reference = "nope"', "target.reference"),
        ('reference = "paper"', 'runs = "no/such/folder"', "target.runs"),
        ('reference = "paper"', 'reference = "paper"\nmetrics = ["mean_cycle_time_s"]', "held out"),
        ('reference = "paper"', 'reference = "paper"\nerrors = ["tantrum"]', "target.errors"),
        ("repetitions = 2", "repetitions = 1", "campaign.repetitions"),
        ("carriers = [3]", 'carriers = [3]\nqueues = ["static"]', "campaign.factors"),
        ("duration_s = 30", "duration_s = -3", "campaign.duration_s"),
        ('profile = "lab"', 'profile = "nowhere"', "profile"),
        ("high = 30.0", "high = 30.0\n[optimiser]\npopsize = 0", "optimiser.popsize"),
        ('name = "t"', 'name = "t"\nbudget = 3', "budget: unknown key"),
        ("high = 30.0", "high = 30.0\n[validation]\nbase_seed = 1", "validation.base_seed"),
        ("high = 30.0", "high = 30.0\n[validation]\nrepetitions = 1", "validation.repetitions"),
    ],
)
def test_a_bad_field_is_one_line_naming_it(tmp_path: Path, old: str, new: str, field: str) -> None:
    assert old in GOOD
    path = write(tmp_path, GOOD.replace(old, new))
    with pytest.raises(ConfigError) as err:
        load_calibration(path)
    message = str(err.value)
    assert "\n" not in message and str(path) in message and field in message


def test_the_command_exits_2_with_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = write(tmp_path, GOOD.replace("high = 30.0", "high = 900.0"))
    assert main(["calibrate", str(path), "-o", str(tmp_path / "out"), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "operator.notice_s" in err and "Traceback" not in err
    assert not (tmp_path / "out").exists()
