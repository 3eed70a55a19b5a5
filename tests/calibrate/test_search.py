"""`spice calibrate` end to end: candidates as campaigns, resumable, deterministic, its outputs.

A small calibration (one parameter, two strategies, 2 x 20 s runs each, the
smallest population scipy keeps) against the paper, and one against imported
real runs (`tests.ros2.bags`, imported with `spice import`'s own function).
"""

from __future__ import annotations

import json
import tomllib
from pathlib import Path

import pytest

from spice.calibrate import calibrate, candidate_id, load_calibration
from spice.cli import main
from spice.log import LogReader
from spice.profiles import load_profile
from spice.ros2.importer import import_bag
from tests.ros2.bags import write_bag

PAPER = """
name = "small"
profile = "lab"
[campaign]
duration_s = 20
repetitions = 2
base_seed = 9
[campaign.factors]
strategy = ["fpsp-sq", "stap"]
carriers = [3]
[target]
reference = "paper"
errors = ["stuck in workstation", "small collision", "straight-line planner"]
[[parameter]]
key = "defects.straight_line_skips_entry_dq"
low = 0.0
high = 0.5
[optimiser]
seed = 3
popsize = 1
maxiter = 0
"""


@pytest.fixture(scope="module")
def calibrated(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    """(the calibration file, its output folder) after one whole calibration by the command."""
    root = tmp_path_factory.mktemp("calibrate")
    path = root / "small.toml"
    path.write_text(PAPER, encoding="utf-8")
    out = root / "out"
    assert main(["calibrate", str(path), "-o", str(out), "--no-progress", "--jobs", "1"]) == 0
    return path, out


def history(out: Path) -> list[dict[str, object]]:
    return [json.loads(line) for line in (out / "history.jsonl").read_text().splitlines()]


def test_every_candidate_is_a_campaign_of_the_same_seeds_with_its_own_profile(
    calibrated: tuple[Path, Path],
) -> None:
    path, out = calibrated
    cal = load_calibration(path)
    records = history(out)
    assert len(records) >= 5  # scipy's smallest population; the start may be one of them
    seeds = None
    for record in records:
        assert record["id"] == candidate_id(record["values"])  # type: ignore[arg-type]
        logs = sorted((out / "candidates" / str(record["id"])).glob("*.mcap"))
        assert len(logs) == len(cal.plan.runs)
        mine = []
        for log in logs:
            with LogReader(log) as reader:
                meta = reader.run_metadata()
            params = json.loads(meta.profile_params or "{}")
            value = record["values"]["defects.straight_line_skips_entry_dq"]  # type: ignore[index]
            assert params["defects"]["straight_line_skips_entry_dq"] == value
            mine.append(json.loads(meta.config)["seed"])
        seeds = seeds or mine
        assert mine == seeds  # common random numbers


def test_the_start_is_evaluated_first_and_the_best_is_written_as_a_profile(
    calibrated: tuple[Path, Path],
) -> None:
    _, out = calibrated
    summary = json.loads((out / "calibration.json").read_text())
    records = history(out)
    lab = load_profile("lab").defects.straight_line_skips_entry_dq
    assert summary["start"]["values"] == {"defects.straight_line_skips_entry_dq": lab}
    assert summary["start"]["id"] == records[0]["id"]
    best = min(records, key=lambda r: r["loss"])  # type: ignore[arg-type, return-value]
    assert summary["best"]["loss"] == best["loss"] <= summary["start"]["loss"]
    fitted = load_profile(out / "fitted.toml")
    assert (
        fitted.defects.straight_line_skips_entry_dq
        == best["values"]["defects.straight_line_skips_entry_dq"]
    )  # type: ignore[index]
    assert fitted.localisation == load_profile("lab").localisation  # the rest as it started
    assert (out / "loss.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # The start and the best again, on the validation campaign's other seeds.
    check = summary["validation"]
    assert check["base_seed"] == 9 + 1000 and check["runs"] == 4
    assert check["holds"] == (check["best"]["loss"] < check["start"]["loss"])
    for which in ("start", "best"):
        logs = sorted((out / "validation" / summary[which]["id"]).glob("*.mcap"))
        assert len(logs) == 4
        with LogReader(logs[0]) as reader:
            seed = json.loads(reader.run_metadata().config)["seed"]
        first = sorted((out / "candidates" / summary[which]["id"]).glob("*.mcap"))[0]
        with LogReader(first) as reader:
            assert json.loads(reader.run_metadata().config)["seed"] != seed
    assert tomllib.loads((out / "fitted.toml").read_text())["name"] == "lab-fitted"


def test_a_rerun_resumes_from_the_history_and_a_killed_one_redoes_only_what_was_lost(
    calibrated: tuple[Path, Path],
) -> None:
    path, out = calibrated
    cal = load_calibration(path)
    before = json.loads((out / "calibration.json").read_text())
    again = calibrate(cal, out, jobs=1, progress=False)
    assert again.simulated == 0
    assert again.best.record() | {"index": 0, "wall_s": 0} == before["best"] | {
        "index": 0,
        "wall_s": 0,
    }
    lines = (out / "history.jsonl").read_text().splitlines()
    # As a kill leaves it: the last two evaluations gone, the one being written torn.
    (out / "history.jsonl").write_text("\n".join(lines[:-2]) + "\n" + lines[-2][:17])
    resumed = calibrate(cal, out, jobs=1, progress=False)
    assert resumed.simulated == 2
    assert [e.loss for e in resumed.evaluations] == [e.loss for e in again.evaluations]


def test_another_calibration_may_not_reuse_the_folder(calibrated: tuple[Path, Path]) -> None:
    path, out = calibrated
    other = path.with_name("other.toml")
    other.write_text(PAPER.replace("high = 0.5", "high = 0.4"), encoding="utf-8")
    assert main(["calibrate", str(other), "-o", str(out), "--no-progress"]) == 2


def test_it_calibrates_to_a_folder_of_imported_real_runs(tmp_path: Path) -> None:
    real = tmp_path / "real"
    real.mkdir()
    for seed in (31, 32):
        bag = write_bag(tmp_path / f"bag-{seed}", storage="sqlite3", seed=seed, duration_s=60.0)
        import_bag(bag.path, real / f"real-{seed}.mcap", strategy="stap")
    path = tmp_path / "real.toml"
    text = (
        PAPER.replace('reference = "paper"', 'runs = "real"')
        .replace(
            'strategy = ["fpsp-sq", "stap"]\ncarriers = [3]', 'strategy = ["stap"]\ncarriers = [6]'
        )
        .replace("duration_s = 20", "duration_s = 60")
        .replace("defects.straight_line_skips_entry_dq", "spread.speed_sd")
        .replace("high = 0.5", "high = 0.3")
    )
    path.write_text(text, encoding="utf-8")
    cal = load_calibration(path)
    result = calibrate(cal, tmp_path / "out", jobs=1, progress=False)
    terms = result.start.terms
    assert "tasks_completed stap c6" in terms and "errors stap c6 small collision" in terms
    assert result.best.loss <= result.start.loss
