"""`spice import` on what is not a whole bag: one line on stderr, exit 2 only when nothing
could be imported."""

from __future__ import annotations

import random
import shutil
from pathlib import Path
from typing import Any

import pytest

from spice.cli import main
from spice.errors import SpiceError
from spice.events import Pose
from spice.log import read_events
from spice.ros2.importer import import_bag
from tests.mutations import mutate
from tests.ros2.bags import Fixture, cut_storage, remove_metadata, write_bag


def _run(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, str, str]:
    capsys.readouterr()
    code = main(["import", *args, "--no-progress"])
    out, err = capsys.readouterr()
    return code, out, err


def test_a_folder_that_is_no_bag(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    (tmp_path / "notes.txt").write_text("not a bag")
    code, _, err = _run(capsys, str(tmp_path), "-o", str(tmp_path / "o.mcap"))
    assert code == 2
    assert err.count("\n") == 1 and "not a rosbag2 bag" in err and str(tmp_path) in err
    assert not (tmp_path / "o.mcap").exists()


def test_a_missing_path_and_a_file_of_another_kind(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    code, _, err = _run(capsys, str(tmp_path / "nope"), "-o", str(tmp_path / "o.mcap"))
    assert code == 2 and "no such file or folder" in err
    other = tmp_path / "run.bag"
    other.write_bytes(b"#ROSBAG V2.0\n")
    code, _, err = _run(capsys, str(other), "-o", str(tmp_path / "o.mcap"))
    assert code == 2 and "not a rosbag2 storage file" in err and err.count("\n") == 1


@pytest.mark.parametrize("storage", ["sqlite3", "mcap"])
def test_without_metadata_the_storage_file_is_read(
    storage: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bag = write_bag(tmp_path / "bag", storage=storage, duration_s=60.0, seed=3)
    whole = import_bag(bag.path, tmp_path / "whole.mcap")
    left = remove_metadata(bag.path)
    code, out, err = _run(capsys, str(bag.path), "-o", str(tmp_path / "o.mcap"))
    assert code == 0
    assert "has no metadata.yaml" in err and left.name in err
    assert "total" in out
    again = import_bag(bag.path, tmp_path / "again.mcap")
    assert {n: c.mapped for n, c in again.topics.items()} == {
        n: c.mapped for n, c in whole.topics.items()
    }


@pytest.mark.parametrize(
    ("storage", "fraction"), [("sqlite3", 0.6), ("sqlite3", 0.3), ("mcap", 0.6)]
)
def test_a_cut_bag_imports_what_is_readable_and_says_what_was_lost(
    storage: str, fraction: float, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bag = write_bag(tmp_path / "bag", storage=storage, duration_s=60.0, seed=4)
    whole = import_bag(bag.path, tmp_path / "whole.mcap")
    cut_storage(bag.path, fraction)
    code, _, err = _run(capsys, str(bag.path), "-o", str(tmp_path / "cut.mcap"))
    assert code == 0 and "cut short" in err
    report = import_bag(bag.path, tmp_path / "again.mcap")
    lost = sum(c.lost for c in report.topics.values())
    assert lost > 0
    for name, counts in report.topics.items():
        assert counts.read + counts.lost == bag.counts[name]
    # what was read is what the whole bag holds, up to where the file was cut
    full = [e for e in read_events(tmp_path / "whole.mcap") if isinstance(e, Pose)]
    kept = [e for e in read_events(tmp_path / "cut.mcap") if isinstance(e, Pose)]
    assert 0 < len(kept) < len(full)
    assert set(kept) <= set(full)
    assert whole.totals().read == report.totals().read + lost


def test_an_mcap_bag_cut_in_its_summary_loses_no_message(tmp_path: Path) -> None:
    bag = write_bag(tmp_path / "bag", storage="mcap", duration_s=30.0, seed=6)
    size = bag.storage_file.stat().st_size
    cut_storage(bag.path, (size - 40) / size)  # the footer and part of the summary
    report = import_bag(bag.path, tmp_path / "cut.mcap")
    assert any("cut short" in note for note in report.notes)
    assert {n: c.read for n, c in report.topics.items()} == bag.counts


def test_a_bag_cut_to_nothing_is_an_error(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bag = write_bag(tmp_path / "bag", duration_s=20.0, seed=5)
    cut_storage(bag.path, 0.001)
    code, _, err = _run(capsys, str(bag.path), "-o", str(tmp_path / "o.mcap"))
    assert code == 2 and err.startswith("spice: error: ") and err.count("\n") == 1
    assert "nothing" in err and not (tmp_path / "o.mcap").exists()


def test_unknown_types_are_listed(mcap_bag: Fixture, tmp_path: Path, capsys: Any) -> None:
    code, out, err = _run(capsys, str(mcap_bag.path), "-o", str(tmp_path / "o.mcap"))
    assert code == 0
    assert "/battery_level (acme_msgs/msg/BatteryLevel)" in err
    line = next(row for row in out.splitlines() if row.startswith("/battery_level"))
    assert line.split()[2] == str(mcap_bag.counts["/battery_level"])  # the raw column


def test_robots_not_in_the_bag_and_bad_options(
    short_bag: Fixture, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = str(tmp_path / "o.mcap")
    code, _, err = _run(capsys, str(short_bag.path), "-o", out, "--robots", "polybot99")
    assert code == 2 and "polybot99" in err and "polybot03" in err
    code, _, err = _run(capsys, str(short_bag.path), "-o", out, "--strategy", "astar")
    assert code == 2 and "--strategy" in err
    code, _, err = _run(capsys, str(short_bag.path), "-o", out, "--last", "0")
    assert code == 2 and "--last" in err
    (tmp_path / "o.mcap").write_bytes(b"")
    code, _, err = _run(capsys, str(short_bag.path), "-o", out)
    assert code == 2 and "--force" in err


@pytest.mark.slow
def test_mutated_bags_import_or_give_one_bag_error(tmp_path: Path) -> None:
    """Regression of the fuzz campaign's bag findings (`bench/fuzz.py`): a damaged sqlite
    cell (IndexError in the salvage), a whole but damaged storage (rosbags' ReaderError,
    apsw's CorruptError), a header shorter than sqlite's, a count column of text, a
    control message under another definition of its type (AttributeError)."""
    seeds = [
        write_bag(tmp_path / f"seed-{storage}", storage=storage, duration_s=8.0, seed=3)
        for storage in ("sqlite3", "mcap")
    ]
    rng = random.Random(1)
    outcomes = {"imported": 0, "refused": 0}
    for i in range(80):
        seed = rng.choice(seeds)
        bag = tmp_path / f"bag-{i}"
        shutil.copytree(seed.path, bag)
        victim = bag / ("metadata.yaml" if rng.random() < 0.2 else seed.storage_file.name)
        victim.write_bytes(mutate(victim.read_bytes(), rng, text=victim.suffix == ".yaml"))
        try:
            import_bag(bag, tmp_path / f"out-{i}.mcap")
            outcomes["imported"] += 1
        except SpiceError as err:
            assert "\n" not in str(err)
            outcomes["refused"] += 1
        shutil.rmtree(bag)
    assert outcomes["imported"] > 0 and outcomes["refused"] > 0
