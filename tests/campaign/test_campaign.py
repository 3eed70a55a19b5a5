"""Campaigns: the design's expansion, seeds, file errors, parallel resumable runs."""

from __future__ import annotations

from pathlib import Path

import duckdb
import pytest

from spice.analysis.ingest import file_digest
from spice.campaign import CampaignError, load_plan, run_campaign, run_seed
from spice.cli import main
from spice.errors import ConfigError, UsageError
from spice.runtime.recording import load_recording

PAPER = Path(__file__).parents[2] / "pipelines" / "paper.toml"

TINY = """
name = "tiny"
duration_s = 20
repetitions = 2
base_seed = 7

[factors]
strategy = ["fpsp-sq", "stap"]
carriers = [3]
"""


def write(tmp_path: Path, text: str, name: str = "c.toml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def test_paper_protocol_expands_to_90_named_runs() -> None:
    plan = load_plan(PAPER)
    assert len(plan.runs) == 90
    names = [run.file_name for run in plan.runs]
    assert len(set(names)) == 90
    assert names[0] == "fpsp-sq-c3-r01.mcap"
    assert names[-1] == "stap-c5-r10.mcap"
    assert {run.config.duration_s for run in plan.runs} == {600.0}
    assert len({run.config.seed for run in plan.runs}) == 90
    assert plan.runs == load_plan(PAPER).runs  # stable


def test_every_planned_run_is_a_valid_config_with_its_strategys_queues() -> None:
    for run in load_plan(PAPER).runs:
        run.config.check()  # raises for a config no run can have
        assert run.config.queues == ("dynamic" if run.config.strategy == "fpsp-dq" else "static")


def test_levels_that_contradict_each_other_are_refused(tmp_path: Path) -> None:
    text = '[factors]\nstrategy = ["fpsp-dq", "stap"]\nqueues = ["dynamic"]\n'
    path = write(tmp_path, text)
    with pytest.raises(ConfigError) as err:
        load_plan(path)
    message = str(err.value)
    assert message.startswith(str(path)) and "'stap'" in message and "--queues" in message
    fine = write(tmp_path, '[factors]\nstrategy = ["fpsp-dq"]\nqueues = ["dynamic"]\n', "ok.toml")
    assert [r.config.queues for r in load_plan(fine).runs] == ["dynamic"]


def test_single_level_factors_stay_out_of_names(tmp_path: Path) -> None:
    plan = load_plan(write(tmp_path, TINY))
    assert [r.file_name for r in plan.runs] == [
        "fpsp-sq-r01.mcap",
        "fpsp-sq-r02.mcap",
        "stap-r01.mcap",
        "stap-r02.mcap",
    ]
    assert all(r.config.carriers == 3 for r in plan.runs)


def test_overrides() -> None:
    plan = load_plan(PAPER, repetitions=2, duration_s=30)
    assert len(plan.runs) == 18
    assert {r.config.duration_s for r in plan.runs} == {30.0}
    with pytest.raises(UsageError, match="--reps 0"):
        load_plan(PAPER, repetitions=0)


def test_adding_a_level_keeps_existing_seeds(tmp_path: Path) -> None:
    before = load_plan(write(tmp_path, TINY))
    grown = TINY.replace('["fpsp-sq", "stap"]', '["fpsp-dq", "stap", "fpsp-sq"]')
    grown = grown.replace("carriers = [3]", "carriers = [3, 5]")
    after = load_plan(write(tmp_path, grown, "grown.toml"))
    assert len(after.runs) == 12
    by_levels = {(r.levels, r.repetition): r.config for r in after.runs}
    for run in before.runs:
        assert by_levels[(run.levels, run.repetition)] == run.config
    assert run_seed(7, {"strategy": "stap", "carriers": 3}, 1) == run_seed(
        7, {"carriers": 3, "strategy": "stap"}, 1
    )


@pytest.mark.parametrize(
    ("text", "named"),
    [
        ("repetitions = 2\nspeed = 3\n", "'speed'"),
        ("[factors]\nwheels = [1, 2]\n", "factors.wheels"),
        ("[factors]\nseed = [1, 2]\n", "factors.seed"),
        ('[factors]\nstrategy = ["stap", "astar"]\n', "factors.strategy: --strategy 'astar'"),
        ("[factors]\ncarriers = [3, 0]\n", "factors.carriers: --carriers 0"),
        ('[factors]\ncarriers = ["five"]\n', "factors.carriers: level 'five'"),
        ("[factors]\ncarriers = []\n", "factors.carriers"),
        ('repetitions = "ten"\n', "repetitions"),
        ("duration_s = -5\n", "duration_s"),
        ("name = \n", "not valid TOML"),
    ],
)
def test_bad_fields_are_one_line_errors_naming_them(tmp_path: Path, text: str, named: str) -> None:
    path = write(tmp_path, text)
    with pytest.raises(ConfigError) as err:
        load_plan(path)
    message = str(err.value)
    assert "\n" not in message
    assert message.startswith(str(path))
    assert named in message


def test_cli_reports_a_bad_file_in_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = write(tmp_path, "[factors]\nwheels = [1]\n")
    assert main(["campaign", str(path), "-o", str(tmp_path / "out"), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "factors.wheels" in err


def digests(folder: Path) -> dict[str, str]:
    return {p.name: load_recording(p).digest for p in sorted(folder.glob("*.mcap"))}


def test_tiny_campaign_runs_resumes_and_reruns_partial_logs(tmp_path: Path) -> None:
    plan = load_plan(write(tmp_path, TINY))
    out = tmp_path / "out"
    first = run_campaign(plan, out, jobs=2, progress=False)
    assert len(first.ran) == 4 and not first.skipped
    with duckdb.connect(str(out / "runs.duckdb"), read_only=True) as con:
        row = con.execute("select count(*) from runs").fetchone()
    assert row == (4,)
    assert not list(out.glob(".*.part"))

    second = run_campaign(plan, out, jobs=2, progress=False)
    assert not second.ran and len(second.skipped) == 4
    assert second.ingest is not None and not second.ingest.added and not second.ingest.replaced

    # A killed campaign: one log cut short, as if its process died mid-write.
    victim = out / "stap-r02.mcap"
    whole = victim.read_bytes()
    victim.write_bytes(whole[: len(whole) // 2])
    stale = out / f".{victim.name}.0123456789ab.part"  # what a killed attempt leaves
    stale.write_bytes(whole[:100])
    third = run_campaign(plan, out, jobs=2, progress=False)
    assert third.ran == [victim] and len(third.skipped) == 3
    assert third.removed == [stale] and not stale.exists()
    assert third.ingest is not None
    # The rerun's log differs from the first only in its wall time (to the ms); when
    # that came out the same, the file is the one already ingested, and unchanged.
    rerun_same = victim.read_bytes() == whole
    assert len(third.ingest.replaced) == (0 if rerun_same else 1)
    with duckdb.connect(str(out / "runs.duckdb"), read_only=True) as con:
        held = con.execute("select digest from runs where file = ?", [str(victim)]).fetchone()
    assert held == (file_digest(victim)[0],)

    # Same logs whatever the number of processes.
    serial = run_campaign(plan, tmp_path / "serial", jobs=1, progress=False)
    assert len(serial.ran) == 4
    assert digests(tmp_path / "serial") == digests(out)


def test_cli_campaign(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = write(tmp_path, TINY)
    out = tmp_path / "cli"
    args = ["campaign", str(path), "--reps", "1", "--duration", "10", "--jobs", "2"]
    assert main([*args, "-o", str(out), "--no-progress"]) == 0
    assert "2 runs, 2 simulated" in capsys.readouterr().out
    assert (out / "runs.duckdb").is_file()


@pytest.mark.parametrize("jobs", [1, 2])
def test_a_failed_run_is_one_line_naming_it(tmp_path: Path, jobs: int) -> None:
    text = TINY.replace("duration_s = 20", 'duration_s = 5\nscenario = "/no/such/floor.toml"')
    plan = load_plan(write(tmp_path, text))
    with pytest.raises(CampaignError) as err:
        run_campaign(plan, tmp_path / "out", jobs=jobs, progress=False)
    message = str(err.value)
    assert "\n" not in message and "/no/such/floor.toml" in message
    assert any(message.startswith(f"run {run.file_name} failed: ConfigError") for run in plan.runs)
    assert not list((tmp_path / "out").iterdir())  # no log, no temporary file left


def test_the_scale_campaign_plans_fleets_on_the_warehouse_and_a_small_one_runs(
    tmp_path: Path,
) -> None:
    plan = load_plan(Path(__file__).parents[2] / "pipelines" / "scale.toml")
    assert len(plan.runs) == 24
    assert {r.config.scenario for r in plan.runs} == {"warehouse"}
    assert sorted({r.config.carriers for r in plan.runs}) == [10, 30, 60, 100]
    fleet = TINY.replace("duration_s = 20", 'duration_s = 20\nscenario = "warehouse"')
    fleet = fleet.replace("carriers = [3]", "carriers = [8, 16]").replace('"fpsp-sq", ', "")
    done = run_campaign(load_plan(write(tmp_path, fleet)), tmp_path / "out", jobs=2, progress=False)
    assert len(done.ran) == 4
    with duckdb.connect(str(tmp_path / "out" / "runs.duckdb"), read_only=True) as con:
        fleets = con.execute("select carriers, count(*) from runs group by 1 order by 1").fetchall()
    assert fleets == [(8, 2), (16, 2)]
