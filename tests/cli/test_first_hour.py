"""Hardening (issue 17): two writers of one path, a floor too full, one-line ingest and
export failures, and what a newcomer met in the first hour (progress in logs, help texts,
shipped campaigns, a real recording replayed, what `errors` means, the wall time)."""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path

import pytest

from spice.campaign.plan import SHIPPED, load_plan
from spice.cli import _parser, main
from spice.errors import LogError
from spice.kernel.config import RunConfig
from spice.log import LogReader
from spice.runtime.simulation import simulate


def _fails(argv: list[str], capsys: pytest.CaptureFixture[str], *expected: str) -> str:
    code = main(argv)
    err = capsys.readouterr().err
    assert code == 2, err
    assert err.startswith("spice: error: ") and err.count("\n") == 1, err
    for text in expected:
        assert text in err, err
    return err


def test_a_path_another_writer_holds_is_refused_and_a_dead_ones_taken_over(
    tmp_path: Path,
) -> None:
    out = tmp_path / "run.mcap"
    lock = tmp_path / ".run.mcap.lock"
    writer = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        lock.write_text(str(writer.pid), encoding="ascii")
        with pytest.raises(LogError, match=f"another spice process \\(pid {writer.pid}\\)"):
            simulate(RunConfig(carriers=2, duration_s=5.0), out, overwrite=True)
        assert not out.exists() and lock.read_text(encoding="ascii") == str(writer.pid)
    finally:
        writer.kill()
        writer.wait()
    # Its writer is gone (a killed run): the claim is taken over and let go at the end.
    simulate(RunConfig(carriers=2, duration_s=5.0), out, overwrite=True)
    with LogReader(out) as log:
        assert log.report.clean
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.mcap"]


@pytest.mark.slow
def test_two_writers_of_one_path_at_once_leave_one_whole_log(tmp_path: Path) -> None:
    out = tmp_path / "run.mcap"
    argv = [sys.executable, "-m", "spice", "run", "--carriers", "5", "--duration", "120"]
    procs = [
        subprocess.Popen([*argv, "-o", str(out), "--force"], stderr=subprocess.PIPE, text=True)
        for _ in range(2)
    ]
    results = [(p.wait(), p.stderr.read() if p.stderr else "") for p in procs]
    assert any(code == 0 for code, _ in results)
    for code, err in results:
        assert code == 0 or (code == 2 and "another spice process" in err), err
    with LogReader(out) as log:
        assert log.report.clean and sum(log.topics().values()) > 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.mcap"]


def test_more_carriers_than_the_floor_holds_is_refused_up_front(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    started = time.perf_counter()
    _fails(["run", "--carriers", "1000000", "-o", str(tmp_path / "r.mcap")], capsys,
           "--carriers 1000000", "holds at most 108 carriers")  # fmt: skip
    assert time.perf_counter() - started < 10
    assert not list(tmp_path.iterdir())


def test_ingest_and_export_that_read_nothing_say_so_in_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(b"not a log")
    _fails(["ingest", str(bad), "--db", str(tmp_path / "db.duckdb")], capsys,
           "nothing was ingested", f"{bad}: not an MCAP file")  # fmt: skip
    err = _fails(["export", str(bad), "--parquet", str(tmp_path / "pq")], capsys,
                 "nothing was exported", f"{bad}: not an MCAP file")  # fmt: skip
    assert "ingested" not in err


@pytest.mark.slow
def test_progress_in_a_log_file_is_lines_not_carriage_returns(tmp_path: Path) -> None:
    campaign = tmp_path / "c.toml"
    campaign.write_text(
        'name = "c"\nduration_s = 400\nrepetitions = 3\n[factors]\ncarriers = [4, 5]\n',
        encoding="utf-8",
    )
    done = subprocess.run(
        [sys.executable, "-m", "spice", "campaign", str(campaign), "-o", str(tmp_path / "out"),
         "--jobs", "2"],
        capture_output=True, text=True, check=True,
    )  # fmt: skip
    assert "\r" not in done.stderr
    counts = [int(line.split()[1].split("/")[0]) for line in done.stderr.splitlines()
              if line.startswith("c: ")]  # fmt: skip
    # The bar moves as runs finish (it stayed at 0 until all were done), and ends at 6.
    assert counts == sorted(counts) and counts[-1] == 6
    assert len(counts) >= 2


def test_every_subcommand_says_what_it_does_in_its_help() -> None:
    parser = _parser()
    commands = next(a for a in parser._actions if a.dest == "command")
    for name, sub in commands.choices.items():  # type: ignore[attr-defined]
        assert sub.description, name
        assert sub.format_help().count(sub.description.split()[0]) >= 1


def test_campaigns_ship_with_the_package_and_run_by_name() -> None:
    assert {"paper", "demo"} <= {p.stem for p in SHIPPED.glob("*.toml")}
    assert SHIPPED.is_relative_to(Path(__import__("spice").__file__).parent)
    plan = load_plan("demo", repetitions=1, duration_s=5)
    assert plan.campaign.name == "demo" and len(plan.runs) == 6
    pyproject = (Path(__file__).parents[2] / "pyproject.toml").read_text(encoding="utf-8")
    assert '"data/pipelines/*.toml"' in pyproject
    licence = (Path(__file__).parents[2] / "LICENSE").read_text(encoding="utf-8")
    assert licence.startswith("MIT License") and 'license = "MIT"' in pyproject


@pytest.fixture(scope="module")
def sample(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("first") / "run.mcap"
    simulate(RunConfig(carriers=3, duration_s=10), path)
    return path


def test_a_real_recording_replayed_says_what_it_is(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], sample: Path
) -> None:
    from spice.ros2.export import export_rosbag2
    from spice.ros2.importer import import_bag

    export_rosbag2(sample, tmp_path / "bag")
    import_bag(tmp_path / "bag", tmp_path / "real.mcap")
    _fails(["replay", str(tmp_path / "real.mcap")], capsys, "is a real recording",
           "spice replan --strategy")  # fmt: skip


def test_metrics_say_which_errors_they_count_and_wall_time_reads_plainly(
    sample: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["metrics", str(sample)]) == 0
    out = capsys.readouterr().out
    assert "ERROR states" in out and "\nerrors  " not in out
    assert main(["info", str(sample)]) == 0
    wall = next(line for line in capsys.readouterr().out.splitlines() if "wall_s" in line)
    value = wall.split()[1]
    assert not value.startswith("0") or value.startswith("0.")
    assert wall.endswith(" s")


@pytest.mark.parametrize("summary", ["kept", "damaged"])
def test_one_corrupt_chunk_leaves_the_readable_prefix(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], summary: str
) -> None:
    """Issue 17 item 11: `spice info` failed for the whole file; now the prefix is read."""
    from tests.log.test_index_split import chunk_indexes

    path = tmp_path / "run.mcap"
    simulate(RunConfig(carriers=3, duration_s=120), path)
    chunks = chunk_indexes(path)
    middle = chunks[len(chunks) // 2]
    data = bytearray(path.read_bytes())
    data[middle.chunk_start_offset + middle.chunk_length - 3] ^= 0xFF  # in its data
    if summary == "damaged":
        data[-40] ^= 0xFF  # the summary's CRC no longer holds: read by streaming
    path.write_bytes(bytes(data))
    assert main(["info", str(path), "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    if summary == "damaged":
        assert not info["closed_cleanly"]
        assert (
            f"the chunk at byte {middle.chunk_start_offset} cannot be read" in (info["end_reason"])
        )
        assert info["end_s"] * 1e9 < middle.message_start_time
    assert main(["metrics", str(path), "--json", "--last", "0"]) == 0
    window = json.loads(capsys.readouterr().out)["window_s"]
    assert window[1] * 1e9 < middle.message_start_time
