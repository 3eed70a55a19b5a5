"""The painter draws the same scene whether fed one event at a time or in batches."""

from __future__ import annotations

from pathlib import Path

from spice.floor import load_map
from spice.log import LogReader
from spice.scenario import load_scenario
from spice.scene import ScenePainter


class _Sink:
    """Collects what a painter writes, as a log would take it."""

    clock_origin_ns = 1_798_000_000 * 1_000_000_000

    def __init__(self) -> None:
        self.topics: list[str] = []
        self.messages: list[tuple[str, int, bytes]] = []

    def add_channel(self, topic: str, schema_name: str, schema: bytes) -> int:
        self.topics.append(topic)
        return len(self.topics) - 1

    def write_message(self, channel: int, t_ns: int, data: bytes) -> None:
        self.messages.append((self.topics[channel], t_ns, data))


def test_batches_and_single_events_draw_the_same(fpsp_dq: Path) -> None:
    with LogReader(fpsp_dq) as log:
        events = list(log.events())
    scenario = load_scenario("lab")
    omap = load_map(scenario.floor)
    one, batched = _Sink(), _Sink()
    painter = ScenePainter(one, scenario, omap)
    for event in events:
        painter.observe(event)
    painter.finish()
    painter = ScenePainter(batched, scenario, omap)
    for i in range(0, len(events), 333):
        painter.observe_all(events[i : i + 333])
    painter.finish()
    assert one.messages == batched.messages
    assert len({topic for topic, _, _ in one.messages}) == 3
    times = [t for _, t, _ in one.messages]
    assert times == sorted(times)


def test_every_state_has_one_colour_in_the_scene_and_the_animations() -> None:
    from spice.events.kinds import CARRIER_STATES
    from spice.report import _animation
    from spice.scene import STATE_COLOURS, carrier_colour, rgba

    assert set(STATE_COLOURS) == set(CARRIER_STATES)
    assert _animation.STATE_COLOURS is STATE_COLOURS
    assert len(set(STATE_COLOURS.values())) == len(STATE_COLOURS)  # told apart
    for state, hex_colour in STATE_COLOURS.items():
        r, g, b, a = carrier_colour(state)
        assert "#" + "".join(f"{round(v * 255):02x}" for v in (r, g, b)) == hex_colour
        assert a == 1.0
    assert carrier_colour("DANCING") == rgba("#ffffff")
