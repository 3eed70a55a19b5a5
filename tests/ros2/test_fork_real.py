"""`spice replan REAL.mcap --strategy S --from T`: a real run forked at T (issue 20).

On the import fixtures' Humble bag (six carriers, 150 s, a layout of its own so
that most real poses do not fit the lab floor's strategies): the fork keeps
the recording before T verbatim, seeds the simulated world with the state
the recording reached, moves and logs the poses that do not fit, replays,
and a failed replan leaves nothing behind."""

from __future__ import annotations

import json
import math
from pathlib import Path

import msgspec
import pytest

from spice.cli import main
from spice.cli._diff import first_divergence
from spice.errors import LogError, UsageError
from spice.events import (
    CarrierJoined,
    Event,
    FaultInjected,
    Pose,
    RunEnded,
    RunStarted,
    StateChanged,
    TaskAssigned,
)
from spice.kernel.config import RunConfig
from spice.kernel.loop import Loop
from spice.log import LogReader, LogWriter, read_events
from spice.ros2.importer import import_bag
from spice.runtime.assemble import assemble, obstacles_of
from spice.runtime.real_fork import MOVED, fork_index
from spice.runtime.real_poses import PoseFitter
from spice.runtime.recording import load_recording
from spice.runtime.replan import replan_log
from spice.runtime.replay import replay
from spice.runtime.state import state_at
from spice.traffic.stap.strategy import layout_of
from tests.ros2.bags import Fixture

FORK_S = 75.0
_FORK_NS = round(FORK_S * 1e9)
STRATEGIES = ("stap", "fpsp-sq", "fpsp-dq")


@pytest.fixture(scope="module")
def real(short_bag: Fixture, tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("fork") / "real.mcap"
    import_bag(short_bag.path, path)
    return path


@pytest.fixture(scope="module")
def forks(real: Path) -> dict[str, Path]:
    out = {}
    for strategy in STRATEGIES:
        out[strategy] = real.with_name(f"fork-{strategy}.mcap")
        replan_log(real, out[strategy], swap={"strategy": strategy}, from_s=FORK_S)
    return out


def _bytes(events: list[Event]) -> list[bytes]:
    return [msgspec.json.encode(e) for e in events]


@pytest.mark.parametrize("strategy", STRATEGIES)
def test_a_fork_keeps_the_recording_before_T_and_replays(
    real: Path, forks: dict[str, Path], strategy: str
) -> None:
    recorded, forked = read_events(real), read_events(forks[strategy])
    k = fork_index(recorded, _FORK_NS)
    assert 0 < k < len(recorded)
    # Everything before T is the recording's, to the byte; only the header is the fork's.
    assert _bytes(forked[1:k]) == _bytes(recorded[1:k])
    header = forked[0]
    assert isinstance(header, RunStarted) and header.strategy == strategy
    assert header.run_id == f"real-short+strategy={strategy}@75s"
    assert all(e.t_ns >= _FORK_NS for e in forked[k:])
    ended = forked[-1]
    assert isinstance(ended, RunEnded) and ended.reason == "completed"
    assert ended.t_ns >= recorded[-1].t_ns
    with LogReader(forks[strategy]) as log:
        meta = log.run_metadata()
    assert meta.fork_ns == _FORK_NS and meta.parent_origin == "real"
    assert meta.parent_run == "real-short"
    result = replay(forks[strategy])
    assert result.complete and result.events == len(forked)
    # `spice diff`: the first divergence is at or after the fork.
    divergence = first_divergence(load_recording(real), load_recording(forks[strategy]))
    assert divergence is not None
    first = divergence[1] or divergence[2]
    assert first.t_ns >= _FORK_NS


@pytest.mark.parametrize("strategy", STRATEGIES)
def test_the_simulated_world_starts_where_the_recording_was(
    real: Path, forks: dict[str, Path], strategy: str
) -> None:
    recorded = read_events(real)
    before = state_at(real, _FORK_NS - 1)
    # What the recording says at T, worked out here from its raw events: each carrier's
    # last state and its task in progress.
    last_state: dict[str, str] = {}
    task: dict[str, int | None] = {}
    for e in recorded:
        if e.t_ns >= _FORK_NS:
            break
        if isinstance(e, StateChanged) and e.source in before["carriers"]:
            last_state[e.source] = e.new
            if e.new == "READY_FOR_TASK":
                task[e.source] = None
        elif isinstance(e, TaskAssigned):
            task[e.carrier] = e.task_id
    assert {c: s["state"] for c, s in before["carriers"].items()} == last_state
    with LogReader(forks[strategy]) as log:
        notes = json.loads(log.run_metadata().derived or "{}")["fork"]
    assert set(notes["carriers"]) == set(before["carriers"])
    after = state_at(forks[strategy], _FORK_NS)
    for cid, note in notes["carriers"].items():
        assert note["recorded"] == last_state[cid]
        if "task" in note:  # a task in progress goes on, with the steps done on it
            assert note["task"] == task[cid]
            assert after["carriers"][cid]["task"]["id"] == task[cid]
            recorded_done = before["carriers"][cid]["task"]["done"]
            assert after["carriers"][cid]["task"]["done"][: len(recorded_done)] == recorded_done
        else:
            assert note["as"] in ("READY_FOR_TASK", "STARTUP")
    if strategy == "stap":
        layout = layout_of(assemble(RunConfig(strategy="stap", scenario="lab")).site)
        cells = [layout.cell_of(c["pose"]["x"], c["pose"]["y"]) for c in after["carriers"].values()]
        assert len(set(cells)) == len(cells)  # one carrier per cell
        assert all(layout.token_grid.is_free(c) for c in cells)


@pytest.mark.parametrize("strategy", STRATEGIES)
def test_poses_that_do_not_fit_are_moved_and_logged(
    forks: dict[str, Path], strategy: str, capsys: pytest.CaptureFixture[str]
) -> None:
    events = read_events(forks[strategy])
    moves = [e for e in events if isinstance(e, FaultInjected) and e.kind == MOVED]
    with LogReader(forks[strategy]) as log:
        notes = json.loads(log.run_metadata().derived or "{}")["fork"]["carriers"]
    # The fixture's workstations stand elsewhere than the lab floor's: poses must move.
    assert moves
    assert {m.target: m.detail for m in moves if m.source == "fork"} == {
        c: n["moved"] for c, n in notes.items() if n["moved"]
    }
    assert all(m.t_ns == events[fork_index(events, _FORK_NS)].t_ns for m in moves)
    assert main(["diff", str(forks[strategy]), str(forks[strategy]), "--json"]) == 0
    shown = json.loads(capsys.readouterr().out)
    assert shown["fork_s"] == FORK_S
    assert [m["carrier"] for m in shown["moved"]["b"]] == [m.target for m in moves]


def test_a_fork_at_the_start_or_after_the_end_is_refused(real: Path, tmp_path: Path) -> None:
    for at in (0.0, 1e6):
        with pytest.raises(UsageError, match="before the recording's end"):
            replan_log(real, tmp_path / "x.mcap", swap={"strategy": "stap"}, from_s=at)
    assert not list(tmp_path.iterdir())


def test_a_failed_replan_leaves_nothing_at_the_output(
    real: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    original = Loop.step

    def crash(self: Loop, inputs: tuple[Event, ...] = ()) -> None:
        if self.now_ns >= _FORK_NS + 10_000_000_000:
            raise RuntimeError("the machine went down")
        original(self, inputs)

    monkeypatch.setattr(Loop, "step", crash)
    out = tmp_path / "cf.mcap"
    with pytest.raises(RuntimeError):
        replan_log(real, out, swap={"strategy": "fpsp-sq"}, from_s=FORK_S)
    assert not list(tmp_path.iterdir())  # no output, no partial file beside it
    out.write_bytes(b"an earlier result")
    with pytest.raises(RuntimeError):
        replan_log(real, out, swap={"strategy": "stap"}, overwrite=True)
    assert out.read_bytes() == b"an earlier result"  # what was there is kept
    assert [p.name for p in tmp_path.iterdir()] == ["cf.mcap"]


def test_a_pose_that_cannot_be_placed_is_one_clear_error() -> None:
    system = assemble(RunConfig(strategy="stap", scenario="lab"))
    fitter = PoseFitter(system.site, obstacles_of(system.config, system.site), stepped=True)
    placed = 0
    with pytest.raises(LogError) as err:
        for i in range(10_000):
            fitter.fit(f"polybot{i:02d}", (4.25, 3.25, 0.0))
            placed += 1
    assert placed == len(fitter.taken) > 20
    message = str(err.value)
    assert f"polybot{placed:02d} at (4.25, 3.25)" in message and "no free STAP cell" in message
    assert "\n" not in message
    system = assemble(RunConfig(strategy="fpsp-sq", scenario="lab"))
    fitter = PoseFitter(system.site, obstacles_of(system.config, system.site), stepped=False)
    g = system.site.geometry["lid_cell"]
    inside = fitter.fit("polybot01", (g.processing.x, g.processing.y, 0.0))
    assert "inside the gantry of lid_cell" in inside.moved
    assert (inside.x, inside.y) in [tuple(s) for s in system.site.parking]
    fitter = PoseFitter(system.site, obstacles_of(system.config, system.site), stepped=False)
    kept = fitter.fit("polybot02", (g.processing.x, g.processing.y, 0.0), "processing", "lid_cell")
    assert kept.moved == "" and (kept.x, kept.y) == (g.processing.x, g.processing.y)


def test_seeds_and_the_report_set_the_real_run_beside_its_counterfactuals(
    real: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    runs = tmp_path / "runs"
    runs.mkdir()
    (runs / "real.mcap").write_bytes(real.read_bytes())
    for strategy in STRATEGIES:
        argv = ["replan", str(real), "--strategy", strategy, "--from", "75", "--seeds", "5"]
        assert main([*argv, "-o", str(runs)]) == 0
    out = capsys.readouterr().out
    assert out.count("[5/5]") == 3
    assert len(list(runs.glob("*.mcap"))) == 16
    assert main(["report", str(runs), "-o", str(tmp_path / "report"), "--no-progress"]) == 0
    report = json.loads((tmp_path / "report" / "report.json").read_text(encoding="utf-8"))
    groups = report["counterfactuals"]
    assert sorted(g["settings"]["strategy"] for g in groups) == sorted(STRATEGIES)
    recorded = read_events(real)
    done_after = sum(type(e).__name__ == "TaskCompleted" and e.t_ns >= _FORK_NS for e in recorded)
    for g in groups:
        assert g["real_run"] == "real-short" and g["fork_s"] == FORK_S
        assert sorted(r["seed"] for r in g["runs"]) == [1, 2, 3, 4, 5]
        tasks = next(m for m in g["metrics"] if m["name"] == "tasks_completed")
        assert tasks["n"] == 5 and tasks["real"] == done_after
        counted = [
            sum(
                type(e).__name__ == "TaskCompleted" and e.t_ns >= _FORK_NS
                for e in read_events(runs / f"{r['run_id'].replace('real-short', 'real')}.mcap")
            )
            for r in g["runs"]
        ]
        assert tasks["min"] == min(counted) and tasks["max"] == max(counted)
        assert math.isclose(tasks["mean"], sum(counted) / 5)
    html = (tmp_path / "report" / "report.html").read_text(encoding="utf-8")
    assert "Counterfactuals of real runs" in html and "recorded&#x27;s percentile" in html


def test_seeds_are_for_real_runs_only(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from spice.runtime.simulation import simulate

    sim = tmp_path / "sim.mcap"
    simulate(RunConfig(carriers=2, duration_s=5.0), sim)
    assert main(["replan", str(sim), "--allocator", "shortest-wait", "--seed", "3",
                 "-o", str(tmp_path / "a.mcap")]) == 2  # fmt: skip
    err = capsys.readouterr().err
    assert "keeps the seed it was recorded with" in err and err.count("\n") == 1
    assert not (tmp_path / "a.mcap").exists()


def test_a_join_on_a_cell_stap_cannot_start_from_is_moved_and_logged(
    real: Path, tmp_path: Path
) -> None:
    """The issue's failure: a carrier switched on where STAP has no free cell."""
    events = read_events(real)
    first = next(e.t_ns for e in events if isinstance(e, StateChanged) and e.source == "polybot03")
    blocked = (2.52, 2.05)  # on the free floor, on no cell an ordinary STAP plan starts from
    # Its poses up to its join (the latest at or before its first transition, else the
    # first after it).
    moved: list[Event] = []
    after = False
    for e in events:
        if isinstance(e, Pose | CarrierJoined) and e.carrier == "polybot03" and not after:
            after = e.t_ns >= first and isinstance(e, Pose)
            e = msgspec.structs.replace(e, x=blocked[0], y=blocked[1])
        moved.append(e)
    with LogReader(real) as log:
        meta = log.metadata()["spice.run"]
    there = tmp_path / "there.mcap"
    with LogWriter(there, metadata=meta, flush_wall_s=None) as log:
        for e in moved:
            log.write(e)
    out = tmp_path / "cf.mcap"
    replan_log(there, out, swap={"strategy": "stap"})
    logged = read_events(out)
    fault = next(e for e in logged if isinstance(e, FaultInjected) and e.kind == MOVED)
    joined = next(e for e in logged if isinstance(e, CarrierJoined) and e.carrier == "polybot03")
    assert fault.target == "polybot03" and fault.t_ns == joined.t_ns
    assert "(2.52, 2.05)" in fault.detail and "STAP cell" in fault.detail
    layout = layout_of(assemble(RunConfig(strategy="stap", scenario="lab")).site)
    assert layout.base.is_free(layout.cell_of(joined.x, joined.y))
    with LogReader(out) as log:
        derived = json.loads(log.run_metadata().derived or "{}")
    assert derived["joins"]["polybot03"]["moved"] == fault.detail
    assert replay(out).complete
