"""Every Python block of docs/notebook.md runs, in order and in one namespace, in the folder
the page's commands made (so its relative paths are the fixture's), and does what it says."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import matplotlib
import pandas as pd
import pytest

import spice
from spice.analysis import metrics_of_log
from spice.events import event_type
from spice.runtime.replay import replay
from tests.notebook.conftest import COMMANDS, Made

DOC = Path(__file__).resolve().parents[2] / "docs" / "notebook.md"
TEXT = DOC.read_text(encoding="utf-8")
BLOCKS = re.findall(r"^```python\n(.*?)^```", TEXT, re.S | re.M)


def test_the_page_shows_the_commands_the_test_runs() -> None:
    for command in COMMANDS:
        assert f"spice {' '.join(command)}" in TEXT
    assert len(BLOCKS) >= 9


@pytest.fixture(scope="module")
def page(made: Made) -> dict[str, Any]:
    """The namespace the page's blocks leave behind."""
    matplotlib.use("Agg")  # the page saves its figure; no window to open
    namespace: dict[str, Any] = {}
    with pytest.MonkeyPatch.context() as patch:
        patch.chdir(made.folder)
        for n, block in enumerate(BLOCKS):
            code = compile(block, f"{DOC.name} block {n + 1}", "exec")
            exec(code, namespace)
    return namespace


def test_it_opens_the_run(page: dict[str, Any], made: Made) -> None:
    run = page["run"]
    assert isinstance(run, spice.Run) and made.folder / run.path == made.run
    assert run.metadata.strategy == "stap" and run.metadata.carriers == 3


def test_its_poses_have_the_columns_it_names(page: dict[str, Any]) -> None:
    poses = page["poses"]
    shown = "['t_s', 't_ns', 'source', 'carrier', 'x', 'y', 'theta', 'v', 'omega']"
    assert str(poses.columns.tolist()) == shown and shown in TEXT
    assert len(poses) == page["run"].topics["/fleet/pose"]
    assert len(page["first"].waypoints) >= 1


def test_its_figure_is_written(page: dict[str, Any], made: Made) -> None:
    figure = made.folder / "polybot01.png"
    assert figure.stat().st_size > 10_000
    one, speed = page["one"], page["speed"]
    assert set(one.carrier) == {"polybot01"}
    # The speed over ground follows the logged body velocity within the pose noise.
    assert abs(speed.mean() - one.v.mean()) < 0.05 and speed.max() > 0.2


def test_its_topics_are_counted(page: dict[str, Any]) -> None:
    topics = page["run"].topics
    assert page["sizes"] == {t: n for t, n in topics.items() if event_type(t) is not None}
    assert set(topics) - set(page["sizes"]) == {"/scene/floor", "/scene/tf", "/scene/entities"}


def test_its_metrics_are_the_run_s(page: dict[str, Any], made: Made) -> None:
    expected = metrics_of_log(made.run).to_json()
    metrics = page["metrics"]
    assert {k: metrics[k] for k in expected} == expected
    assert page["whole"]["window_s"][0] == 0.0
    row = page["row"]
    assert isinstance(row, pd.Series) and row["tasks_completed"] == metrics["tasks_completed"]
    assert len(row) == 8


def test_its_state_and_replay(page: dict[str, Any], made: Made) -> None:
    assert page["state"]["t_s"] == 30.0 and len(page["state"]["carriers"]) == 3
    check = page["check"]
    assert check.ok and check.digest == replay(made.run).digest


def test_its_sql_answers(page: dict[str, Any]) -> None:
    per_run = page["per_run"]
    assert per_run.run_id.tolist() == [page["run"].metadata.run_id]
    speeds = page["speeds"]
    assert speeds.carrier.tolist() == ["polybot01", "polybot02", "polybot03"]
    by_pandas = page["poses"].groupby("carrier").v.mean()
    assert speeds.mean_v.tolist() == pytest.approx(by_pandas.tolist())
