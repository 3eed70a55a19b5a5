"""`spice plot --heat`: a PNG of a log or of a database, its cells the views' numbers, and
one-line errors for what a user can get wrong."""

from __future__ import annotations

import re
import shutil
from pathlib import Path

import duckdb
import numpy as np
import pytest
from matplotlib.collections import QuadMesh
from matplotlib.figure import Figure
from PIL import Image

from spice.analysis.ingest import ingest_runs
from spice.cli import main
from spice.events import Pose, RunEnded
from spice.kernel.config import RunConfig
from spice.log import LogReader
from spice.report.heatplot import plot_heat_source
from spice.runtime.simulation import simulate


@pytest.fixture(scope="module")
def runs(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path, Path]:
    """Two short STAP runs (3 and 4 carriers) and a database of both."""
    folder = tmp_path_factory.mktemp("heat")
    three, four = folder / "stap-3.mcap", folder / "stap-4.mcap"
    simulate(RunConfig(carriers=3, duration_s=40, seed=1), three)
    simulate(RunConfig(carriers=4, duration_s=40, seed=2), four)
    db = folder / "runs.duckdb"
    assert not ingest_runs([three, four], db).failed
    return three, four, db


def mesh_values(fig: Figure) -> list[np.ndarray]:
    """The coloured cells' values of each panel that has cells (not the colour bar)."""
    return [
        np.ma.compressed(c.get_array())
        for ax in fig.axes
        if ax.get_title(loc="left")
        for c in ax.collections
        if isinstance(c, QuadMesh)
    ]


def pose_time_ns(log: Path) -> int:
    """Sum over carriers of their time from their first pose to the run's end."""
    with LogReader(log) as reader:
        first: dict[str, int] = {}
        for event in reader.events([Pose.topic]):
            assert isinstance(event, Pose)
            first.setdefault(event.carrier, event.t_ns)
        (end,) = [e.t_ns for e in reader.events([RunEnded.topic])]
    return sum(end - t for t in first.values())


def one_error_line(capsys: pytest.CaptureFixture[str]) -> str:
    err = capsys.readouterr().err
    assert err.endswith("\n") and err.count("\n") == 1, err
    assert err.startswith("spice: error: ")
    return err


@pytest.mark.parametrize("quantity", ["occupied", "waiting", "contacts"])
def test_plot_heat_writes_a_png_of_the_size_it_prints(
    runs: tuple[Path, Path, Path],
    tmp_path: Path,
    quantity: str,
    capsys: pytest.CaptureFixture[str],
) -> None:
    out = tmp_path / "heat.png"
    assert main(["plot", str(runs[0]), "--heat", quantity, "-o", str(out)]) == 0
    printed = re.search(r"\((\d+) x (\d+) px\)", capsys.readouterr().out)
    assert printed is not None
    with Image.open(out) as image:
        assert image.format == "PNG"
        assert image.size == (int(printed[1]), int(printed[2]))
        pixels = np.asarray(image.convert("RGB")).astype(int)
    # The palette's reds (R high, B low) appear only where cells are drawn.
    reddish = (pixels[..., 0] > 200) & (pixels[..., 2] < 90) & (pixels[..., 1] < 200)
    assert reddish.any() or quantity == "contacts"


def test_the_cells_drawn_are_all_the_carriers_time(runs: tuple[Path, Path, Path]) -> None:
    fig = plot_heat_source(runs[0], "occupied", last_s=None)
    (values,) = mesh_values(fig)
    assert round(values.sum() * 1e9) == pose_time_ns(runs[0])
    waiting = plot_heat_source(runs[0], "waiting", last_s=None)
    (stood,) = mesh_values(waiting)
    assert 0 < stood.sum() < values.sum()


def test_a_database_is_one_panel_per_strategy_and_carriers(
    runs: tuple[Path, Path, Path],
) -> None:
    three, four, db = runs
    fig = plot_heat_source(db, "occupied", last_s=None)
    titles = sorted(ax.get_title(loc="left") for ax in fig.axes if ax.get_title(loc="left"))
    assert titles == ["stap, 3 carriers (1 run)", "stap, 4 carriers (1 run)"]
    totals = sorted(round(v.sum() * 1e9) for v in mesh_values(fig))
    assert totals == sorted([pose_time_ns(three), pose_time_ns(four)])
    picked = plot_heat_source(db, "occupied", last_s=None, carriers=4)
    assert [round(v.sum() * 1e9) for v in mesh_values(picked)] == [pose_time_ns(four)]


def test_the_same_database_gives_the_same_bytes(
    runs: tuple[Path, Path, Path], tmp_path: Path
) -> None:
    for name in ("a.png", "b.png"):
        assert main(["plot", str(runs[2]), "--heat", "waiting", "-o", str(tmp_path / name)]) == 0
    assert (tmp_path / "a.png").read_bytes() == (tmp_path / "b.png").read_bytes()


@pytest.mark.parametrize(
    ("args", "says"),
    [
        (["--heat", "busy"], "expected one of occupied, waiting, contacts"),
        (["--heat", "waiting", "--at", "5"], "--at"),
        (["--heat", "waiting", "--last", "-1"], "--last -1"),
        (["--strategy", "stap"], "add --heat"),
    ],
)
def test_bad_heat_options_are_one_line(
    runs: tuple[Path, Path, Path],
    tmp_path: Path,
    args: list[str],
    says: str,
    capsys: pytest.CaptureFixture[str],
) -> None:
    out = tmp_path / "x.png"
    assert main(["plot", str(runs[0]), *args, "-o", str(out)]) == 2
    assert says in one_error_line(capsys)
    assert not out.exists()


def test_database_errors_are_one_line(
    runs: tuple[Path, Path, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    db = str(runs[2])
    out = str(tmp_path / "x.png")
    assert main(["plot", db, "-o", out]) == 2
    assert "--heat" in one_error_line(capsys)
    assert main(["plot", db, "--heat", "waiting", "--strategy", "nope", "-o", out]) == 2
    assert "stap x 3, stap x 4" in one_error_line(capsys)
    old = Path(shutil.copy(db, tmp_path / "old.duckdb"))
    con = duckdb.connect(str(old))
    con.execute("DROP MACRO TABLE heat_groups_over")
    con.close()
    assert main(["plot", str(old), "--heat", "waiting", "-o", out]) == 2
    assert "spice ingest" in one_error_line(capsys)
