"""The `spice` command as a user runs it: output, exit codes, one-line errors."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from spice.cli import main
from spice.kernel.config import RunConfig
from spice.runtime.simulation import simulate


@pytest.fixture(scope="module")
def sample(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("cli") / "run.mcap"
    simulate(RunConfig(carriers=3, duration_s=10), path)
    return path


def spice(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "spice", *args], capture_output=True, text=True, check=False
    )


def test_info_of_a_clean_log(sample: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["info", str(sample), "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["closed_cleanly"] is True
    topics = {t["topic"]: t for t in info["topics"]}
    # 10 Hz poses per carrier from its join on; the run ends 10 s after the last join.
    assert topics["/fleet/pose"]["rate_hz"] == pytest.approx(30.0, rel=0.3)
    assert topics["/run/started"]["messages"] == 1
    assert info["metadata"]["spice.run"]["strategy"] == "stap"
    assert info["duration_s"] > 10.0


def test_info_of_a_truncated_log_is_not_an_error(sample: Path, tmp_path: Path) -> None:
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(sample.read_bytes()[: sample.stat().st_size // 2])
    result = spice("info", str(cut))
    assert result.returncode == 0
    assert "closed     NO" in result.stdout
    assert "messages readable" in result.stdout


def test_events_filters_and_limit(sample: Path, capsys: pytest.CaptureFixture[str]) -> None:
    args = ["events", str(sample), "--topic", "/fleet/pose", "--since", "2", "--until", "3"]
    assert main(args) == 0
    lines = [json.loads(line) for line in capsys.readouterr().out.splitlines()]
    assert len(lines) == 10 * len({line["carrier"] for line in lines})  # 10 Hz each
    assert all(line["topic"] == "/fleet/pose" for line in lines)
    assert all(2e9 <= line["t_ns"] < 3e9 for line in lines)
    assert main(["events", str(sample), "--limit", "4"]) == 0
    assert len(capsys.readouterr().out.splitlines()) == 4


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["info", "missing.mcap"], "missing.mcap: no such file"),
        (["events", "{sample}", "--topic", "/nope"], "no topic /nope; the log has /run/started"),
        (["info", "{text}"], "not an MCAP file"),
        (["events", "{sample}", "--limit", "-1"], "--limit -1"),
    ],
)
def test_errors_are_one_line_with_exit_code_2(
    sample: Path, tmp_path: Path, args: list[str], message: str
) -> None:
    text = tmp_path / "notes.txt"
    text.write_text("not a log\n")
    args = [a.format(sample=sample, text=text) for a in args]
    result = spice(*args)
    assert result.returncode == 2
    assert result.stdout == ""
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in result.stderr
    assert lines[0].startswith("spice: error: ") and message in lines[0]


def test_run_writes_a_log_and_refuses_to_overwrite_it(tmp_path: Path) -> None:
    out = tmp_path / "runs" / "stap-3.mcap"
    args = ["run", "--carriers", "3", "--duration", "5", "-o", str(out)]
    result = spice(*args)
    assert result.returncode == 0, result.stderr
    assert "x real time" in result.stdout
    assert spice("info", str(out)).returncode == 0
    before = out.read_bytes()
    again = spice(*args)
    assert again.returncode == 2 and "--force" in again.stderr
    assert out.read_bytes() == before
    assert spice(*args, "--force").returncode == 0


@pytest.mark.parametrize(
    ("args", "field"),
    [
        (["--strategy", "astar"], "--strategy"),
        (["--carriers", "0"], "--carriers"),
        (["--allocator", "random"], "--allocator"),
        (["--duration", "-5"], "--duration"),
        (["--floor", "nowhere.toml"], "nowhere.toml"),
    ],
)
def test_run_refuses_bad_arguments_in_one_line(tmp_path: Path, args: list[str], field: str) -> None:
    result = spice("run", *args, "-o", str(tmp_path / "x.mcap"))
    assert result.returncode == 2
    assert len(result.stderr.strip().splitlines()) == 1 and field in result.stderr
    assert not (tmp_path / "x.mcap").exists()


@pytest.mark.parametrize(
    ("change", "field"),
    [
        (('type = "lid"', 'type = "lids"'), "type"),
        (("x = 2.5\ny = 2.5", "x = 20.5\ny = 2.5"), "x"),
        (("count = 5", "count = 0"), "count"),
        (("x = 7.0\ny = 4.0", "x = 7.0\ny = 3.0"), "fuses_cell"),  # on the wall
    ],
)
def test_a_bad_scenario_is_refused_naming_the_field(
    tmp_path: Path, change: tuple[str, str], field: str
) -> None:
    from spice.scenario import load_scenario

    lab = load_scenario("lab")
    assert lab.source is not None
    text = lab.source.read_text().replace('"../maps/a4_lab.yaml"', f'"{lab.floor}"')
    assert change[0] in text
    bad = tmp_path / "bad.toml"
    bad.write_text(text.replace(change[0], change[1], 1))
    result = spice("run", "--floor", str(bad), "-o", str(tmp_path / "x.mcap"))
    assert result.returncode == 2, result.stdout
    line = result.stderr.strip()
    assert len(line.splitlines()) == 1 and "bad.toml" in line and field in line, line
