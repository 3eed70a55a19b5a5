"""A campaign's logs without their viewer channels (`--no-scene`, a calibration's
candidates) hold the same events as with them."""

from __future__ import annotations

from pathlib import Path

from spice.campaign import load_plan, run_campaign
from spice.log import LogReader

PLAN = """
name = "tiny"
scenario = "lab"
duration_s = 10
repetitions = 1
base_seed = 3

[factors]
strategy = ["stap"]
carriers = [2]
"""


def test_no_scene_leaves_the_viewer_channels_out_and_the_events_as_they_were(
    tmp_path: Path,
) -> None:
    (tmp_path / "tiny.toml").write_text(PLAN, encoding="utf-8")
    plan = load_plan(tmp_path / "tiny.toml")
    painted = run_campaign(plan, tmp_path / "painted", jobs=1, progress=False)
    bare = run_campaign(plan, tmp_path / "bare", jobs=1, progress=False, scene=False)
    (a,), (b,) = painted.ran, bare.ran
    with LogReader(a) as with_scene, LogReader(b) as without:
        assert {t for t in with_scene.topics() if t.startswith("/scene/")} == {
            "/scene/floor", "/scene/tf", "/scene/entities",
        }  # fmt: skip
        assert not [t for t in without.topics() if t.startswith("/scene/")]
        assert list(with_scene.events()) == list(without.events())
