"""The `spice` command as a user runs it: output, exit codes, one-line errors."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from spice.cli import main
from spice.sample import write_sample


@pytest.fixture
def sample(tmp_path: Path) -> Path:
    path = tmp_path / "sample.mcap"
    write_sample(path, carriers=3, duration_s=10)
    return path


def spice(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "spice", *args], capture_output=True, text=True, check=False
    )


def test_info_of_a_clean_log(sample: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["info", str(sample), "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["closed_cleanly"] is True
    assert info["duration_s"] == pytest.approx(10.0)
    topics = {t["topic"]: t for t in info["topics"]}
    assert topics["/fleet/pose"]["messages"] == 300
    assert topics["/fleet/pose"]["rate_hz"] == pytest.approx(30.0)
    assert info["metadata"]["spice.run"]["kind"] == "sample"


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
    assert len(lines) == 30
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


def test_demo_writes_a_log(tmp_path: Path) -> None:
    out = tmp_path / "runs" / "demo.mcap"
    result = spice("demo", "-o", str(out), "--duration", "5")
    assert result.returncode == 0, result.stderr
    assert spice("info", str(out)).returncode == 0
