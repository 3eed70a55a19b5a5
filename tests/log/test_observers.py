"""More than one observer of a log: a group, or the one observer itself."""

from __future__ import annotations

from pathlib import Path

import pytest

from spice.events import Event, Heartbeat
from spice.log import LogWriter, ObserverGroup, observers


class _Seen:
    def __init__(self, name: str, log: list[str], fail: bool = False) -> None:
        self.name, self.log, self.fail = name, log, fail

    def observe(self, event: Event) -> None:
        self.log.append(f"{self.name}:{event.t_ns}")

    def finish(self) -> None:
        self.log.append(f"{self.name}:finish")
        if self.fail:
            raise RuntimeError(self.name)


def test_one_observer_is_used_as_is_and_none_is_none() -> None:
    one = _Seen("a", [])
    assert observers(None, one, None) is one
    assert observers(None) is None and observers() is None


def test_a_group_shows_each_event_to_all_in_order(tmp_path: Path) -> None:
    seen: list[str] = []
    group = observers(_Seen("a", seen), _Seen("b", seen))
    assert isinstance(group, ObserverGroup)
    with LogWriter(tmp_path / "x.mcap") as log:
        log.observe(group)
        log.write(Heartbeat(t_ns=5, source="polybot01"))
    assert seen == ["a:5", "b:5", "a:finish", "b:finish"]


def test_every_member_finishes_when_one_fails() -> None:
    seen: list[str] = []
    group = observers(_Seen("a", seen, fail=True), _Seen("b", seen))
    assert group is not None
    with pytest.raises(RuntimeError, match="a"):
        group.finish()
    assert seen == ["a:finish", "b:finish"]
