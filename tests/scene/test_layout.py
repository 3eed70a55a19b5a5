"""The Foxglove layout in docs/ names only what a run log has."""

from __future__ import annotations

import json
import re
from pathlib import Path

from mcap.reader import make_reader

from spice.log import LogReader

LAYOUT = Path(__file__).resolve().parents[2] / "docs" / "foxglove-layout.json"


def test_every_topic_and_field_the_layout_reads_is_in_a_run(fpsp_dq: Path) -> None:
    layout = json.loads(LAYOUT.read_text(encoding="utf-8"))
    panels = layout["configById"]
    assert {p.split("!")[0] for p in panels} == {"3D", "StateTransitions", "Plot"}
    with LogReader(fpsp_dq) as log:
        topics = log.topics()
        fields = {c.topic: c.event_type for c in log.channels.values()}
    scene_topics = set(panels["3D!spicefloor"]["topics"])
    assert scene_topics <= set(topics)
    paths = [p["value"] for config in panels.values() for p in config.get("paths", [])]
    assert paths
    for path in paths:
        # A message path: /topic{filter}.field
        match = re.fullmatch(r"(/[a-z_/]+)(\{[^}]*\})?\.([a-z_]+)", path)
        assert match, path
        topic, _, field = match.groups()
        cls = fields.get(topic)
        assert cls is not None and field in cls.__struct_fields__, path


def test_the_layout_tiles_every_panel_it_configures() -> None:
    layout = json.loads(LAYOUT.read_text(encoding="utf-8"))

    def leaves(node: object) -> set[str]:
        if isinstance(node, str):
            return {node}
        assert isinstance(node, dict)
        return leaves(node["first"]) | leaves(node["second"])

    assert leaves(layout["layout"]) == set(layout["configById"])


def test_the_frames_the_layout_hides_are_the_labs_queue_points(fpsp_dq: Path) -> None:
    # Their axes would clutter the floor: each is drawn as a disc with an arrow instead.
    layout = json.loads(LAYOUT.read_text(encoding="utf-8"))
    hidden = layout["configById"]["3D!spicefloor"]["transforms"]
    with open(fpsp_dq, "rb") as f:
        frames = {
            t["child_frame_id"]
            for _, channel, message in make_reader(f).iter_messages(topics=["/scene/tf"])
            for t in json.loads(message.data)["transforms"]
        }
    queues = {frame for frame in frames if frame.startswith("queue/")}
    assert queues and hidden == {f"frame:{q}": {"visible": False} for q in queues}
