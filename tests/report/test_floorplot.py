"""`spice plot` and the floor plot: files, pixels, one line per carrier, plans at an instant."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from matplotlib.figure import Figure
from PIL import Image

from spice.cli import main
from spice.events import (
    Event,
    GoalReached,
    PlanEmitted,
    Pose,
    StateChanged,
    StepAdvanced,
    Waypoint,
)
from spice.kernel.config import RunConfig
from spice.log import LogReader, LogWriter
from spice.report import FIGSIZE, draw_traces, plot_run, read_snapshot, read_traces
from spice.runtime.simulation import simulate

S = 1_000_000_000
CARRIERS = ("polybot01", "polybot02", "polybot03")


@pytest.fixture(scope="module")
def run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("run") / "r.mcap"
    simulate(RunConfig(duration_s=20, carriers=3), path)
    return path


def write_log(path: Path, events: list[Event]) -> Path:
    with LogWriter(path) as log:
        for event in events:
            log.write(event)
    return path


def png_pixels(path: Path) -> np.ndarray:
    with Image.open(path) as image:
        assert image.format == "PNG"
        return np.asarray(image.convert("RGB"))


def one_error_line(capsys: pytest.CaptureFixture[str]) -> str:
    err = capsys.readouterr().err
    assert err.endswith("\n") and err.count("\n") == 1, err
    assert err.startswith("spice: error: ")
    return err


@pytest.mark.parametrize("extra", [[], ["--at", "10"], ["--from", "5", "--until", "15"]])
def test_plot_writes_a_png_of_the_expected_size(
    run: Path, tmp_path: Path, extra: list[str], capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "run.png"
    assert main(["plot", str(run), "-o", str(out), "--dpi", "60", *extra]) == 0
    assert "wrote" in capsys.readouterr().out
    pixels = png_pixels(out)
    assert pixels.shape[:2] == (round(FIGSIZE[1] * 60), round(FIGSIZE[0] * 60))
    colours = np.unique(pixels.reshape(-1, 3), axis=0)
    assert len(colours) > 20  # map, workstations, carriers, text: not a blank canvas


@pytest.mark.parametrize("suffix", [".svg", ".pdf"])
def test_the_format_follows_the_extension(run: Path, tmp_path: Path, suffix: str) -> None:
    out = tmp_path / f"run{suffix}"
    assert main(["plot", str(run), "-o", str(out)]) == 0
    head = out.read_bytes()[:200]
    assert (b"<svg" in head) if suffix == ".svg" else head.startswith(b"%PDF")


def test_an_unknown_extension_is_one_line(
    run: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["plot", str(run), "-o", str(tmp_path / "run.jpg")]) == 2
    assert ".png, .svg, .pdf" in one_error_line(capsys)


def test_the_same_run_gives_the_same_png(run: Path, tmp_path: Path) -> None:
    first, second = tmp_path / "a.png", tmp_path / "b.png"
    assert main(["plot", str(run), "-o", str(first), "--dpi", "40"]) == 0
    assert main(["plot", str(run), "-o", str(second), "--dpi", "40"]) == 0
    assert first.read_bytes() == second.read_bytes()


def test_the_figure_has_one_trace_line_per_carrier(run: Path) -> None:
    fig = plot_run(run)
    ax = fig.axes[0]
    traces = [line for line in ax.get_lines() if line.get_gid() in CARRIERS]
    assert sorted(line.get_gid() for line in traces) == list(CARRIERS)
    assert [t.get_text() for t in ax.get_legend().get_texts()][:3] == list(CARRIERS)
    assert "lab-stap-3-s1" in ax.get_title(loc="left")


def test_draw_traces_draws_each_carrier_once_along_its_poses(run: Path) -> None:
    with LogReader(run) as log:
        traces = read_traces(log, 5 * S, 15 * S)
    ax = Figure().add_subplot()
    lines = draw_traces(ax, traces, {c: f"C{i}" for i, c in enumerate(CARRIERS)})
    assert [line.get_label() for line in lines] == sorted(traces)
    for line in lines:
        trace = traces[line.get_gid()]
        x = np.asarray(line.get_xdata(), dtype=float)
        # Thinned, never invented: each drawn point is a logged pose, first and last kept.
        assert np.isin(x[~np.isnan(x)], trace.x).all()
        assert x[0] == trace.x[0] and x[-1] == trace.x[-1]


def test_at_draws_one_disc_per_carrier_on_the_floor(run: Path) -> None:
    fig = plot_run(run, at_s=15)
    ax = fig.axes[0]
    discs = sorted(p.get_gid() for p in ax.patches if p.get_gid() in CARRIERS)
    with LogReader(run) as log:
        on_floor = sorted(read_traces(log, 13 * S, 15 * S + 1))
    assert discs == on_floor and discs
    assert "t = 15.0 s" in ax.get_title(loc="left")


def test_the_plan_in_force_starts_at_the_current_step(tmp_path: Path) -> None:
    wps = tuple(Waypoint(x=0.25 + 0.5 * i, y=1.25) for i in range(5))
    log = write_log(
        tmp_path / "plan.mcap",
        [
            StateChanged(t_ns=0, source="polybot01", old="STARTUP", new="ENQUEUED"),
            StateChanged(t_ns=0, source="lid_cell", old="STARTUP", new="READY_FOR_ROBOT"),
            PlanEmitted(
                t_ns=S,
                source="stap",
                carrier="polybot01",
                planner="stap",
                start_step=2,
                waypoints=wps,
            ),
            StepAdvanced(t_ns=2 * S, source="stap", step=4),
            Pose(t_ns=2 * S, source="sim", carrier="polybot01", x=1.2, y=1.25, theta=0.0),
            GoalReached(t_ns=4 * S, source="stap", carrier="polybot01", purpose="queue"),
            Pose(t_ns=4 * S, source="sim", carrier="polybot01", x=2.2, y=1.25, theta=0.0),
        ],
    )
    with LogReader(log) as reader:
        at_3 = read_snapshot(reader, 3 * S, {"lid_cell"})
        at_5 = read_snapshot(reader, 5 * S, {"lid_cell"})
        at_9 = read_snapshot(reader, 9 * S, {"lid_cell"})
    (carrier,) = at_3.carriers
    assert carrier.plan == tuple((w.x, w.y) for w in wps[2:])  # step 4 - start step 2
    assert (carrier.x, carrier.state, at_3.step) == (1.2, "ENQUEUED", 4)
    assert at_3.stations == {"lid_cell": "READY_FOR_ROBOT"}
    assert at_5.carriers[0].plan == ()  # the goal was reached: no plan in force
    assert at_9.carriers == ()  # no pose for 5 s: the carrier is not on the floor


def test_at_beyond_the_end_is_one_line(
    run: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "late.png"
    assert main(["plot", str(run), "-o", str(out), "--at", "9999"]) == 2
    assert "--at 9999" in one_error_line(capsys)
    assert not out.exists()


@pytest.mark.parametrize(
    "args",
    [["--from", "15", "--until", "5"], ["--until", "9999"], ["--at", "5", "--from", "1"]],
)
def test_bad_spans_are_one_line(
    run: Path, tmp_path: Path, args: list[str], capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["plot", str(run), "-o", str(tmp_path / "x.png"), *args]) == 2
    one_error_line(capsys)


def test_a_log_without_run_started_is_one_line_unless_the_scenario_is_given(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    poses = [
        Pose(
            t_ns=i * S // 10, source="sim", carrier="polybot01", x=4.25, y=1.25 + i / 100, theta=0.0
        )
        for i in range(30)
    ]
    log = write_log(tmp_path / "bare.mcap", poses)
    out = tmp_path / "bare.png"
    assert main(["plot", str(log), "-o", str(out)]) == 2
    err = one_error_line(capsys)
    assert str(log) in err and "RunStarted" in err and "--scenario" in err
    assert main(["plot", str(log), "-o", str(out), "--scenario", "lab"]) == 0
    assert len(np.unique(png_pixels(out).reshape(-1, 3), axis=0)) > 20


def test_a_fleet_is_drawn_by_state_with_its_numbers_and_one_trace_key(tmp_path: Path) -> None:
    path = tmp_path / "fleet.mcap"
    simulate(RunConfig(scenario="warehouse", carriers=30, duration_s=20), path, scene=False)
    fig = plot_run(path, at_s=15)
    ax = fig.axes[0]
    keys = [t.get_text() for t in ax.get_legend().get_texts()]
    assert not any(k.startswith("carrier0") for k in keys)
    assert set(keys) & {"FIND_WORKSTATION", "ENQUEUED", "READY_FOR_TASK", "REGISTER_WORK"}
    discs = [p for p in ax.patches if (p.get_gid() or "").startswith("carrier")]
    assert len(discs) == 30
    labels = [t.get_text() for t in ax.texts if (t.get_gid() or "").startswith("carrier:")]
    assert all(label.isdigit() for label in labels) and len(labels) == 30
    traces = plot_run(path).axes[0]
    assert traces.get_legend().get_texts()[0].get_text() == "30 carriers' traces"
