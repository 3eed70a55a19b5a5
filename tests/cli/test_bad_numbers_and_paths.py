"""Issue 17 items 1-5: numbers a run cannot hold, empty queries, paths under a file, a full
disk and unreadable campaign files are one line on stderr and exit 2, never a traceback."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from spice.cli import main
from spice.kernel.config import RunConfig
from spice.runtime.simulation import simulate


@pytest.fixture(scope="module")
def log(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("bad") / "run.mcap"
    simulate(RunConfig(carriers=2, duration_s=20.0), path)
    return path


def _fails(argv: list[str], capsys: pytest.CaptureFixture[str], *expected: str) -> None:
    code = main(argv)
    err = capsys.readouterr().err
    assert code == 2, err
    # One error line (a progress bar may have drawn before it: not an error line).
    assert [line for line in err.splitlines() if "error" in line] == [err.splitlines()[-1]], err
    assert "Traceback" not in err, err
    for text in expected:
        assert text in err, err


@pytest.mark.parametrize("value", ["nan", "inf", "-inf", "1e300"])
def test_times_a_run_cannot_hold_are_refused_by_every_option(
    value: str, log: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = str(tmp_path / "x.mcap")
    for option, argv in (
        ("--since", ["events", str(log), "--since", value]),
        ("--last", ["metrics", str(log), "--last", value]),
        ("--from", ["replan", str(log), "--from", value, "-o", out]),
        ("--duration", ["run", "--duration", value, "-o", out]),
        ("--at", ["state", str(log), "--at", value]),
    ):
        _fails(argv, capsys, "finite number of seconds", option)
    assert not Path(out).exists()


def test_a_scenario_time_past_what_a_run_holds_names_its_field(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from spice.scenario import load_scenario

    shipped = load_scenario("lab").source
    assert shipped is not None
    text = shipped.read_text(encoding="utf-8").replace("fuses = 5.0", "fuses = 1e300")
    floor = (shipped.parent / "../maps/a4_lab.yaml").resolve()
    text = "\n".join(
        f'floor = "{floor}"' if line.startswith("floor = ") else line for line in text.splitlines()
    )
    scenario = tmp_path / "big.toml"
    scenario.write_text(text, encoding="utf-8")
    _fails(
        ["run", "--scenario", str(scenario), "-o", str(tmp_path / "r.mcap")],
        capsys,
        "processing.fuses",
    )


def test_an_empty_query_says_so(
    log: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    db = tmp_path / "runs.duckdb"
    assert main(["ingest", str(log), "--db", str(db)]) == 0
    capsys.readouterr()
    for query in ("", "-- only a comment"):
        _fails(["sql", str(db), query], capsys, "no SQL statement")


def test_an_output_under_a_file_or_on_a_full_disk_is_one_line(
    log: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    blocker = tmp_path / "afile"
    blocker.write_text("mine", encoding="utf-8")
    _fails(["run", "--duration", "5", "-o", str(blocker / "r.mcap")], capsys, "is a file")
    _fails(["export", str(log), "--parquet", str(blocker)], capsys, str(blocker))
    assert blocker.read_text(encoding="utf-8") == "mine"  # nothing written is lost
    if os.path.exists("/dev/full"):
        _fails(["run", "--duration", "5", "-o", "/dev/full", "--force"], capsys, "No space")


def test_an_empty_or_binary_campaign_file_is_refused(
    log: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    empty = tmp_path / "empty.toml"
    empty.write_text("", encoding="utf-8")
    _fails(["campaign", str(empty), "-o", str(tmp_path / "c1")], capsys, "empty campaign file")
    _fails(["campaign", str(log), "-o", str(tmp_path / "c2")], capsys, "not valid TOML")
    assert not (tmp_path / "c1").exists() or not any((tmp_path / "c1").iterdir())
