"""The strategy registry: the built-ins by entry point, a new one by one registration."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest

from spice.checks import check_log
from spice.errors import UsageError
from spice.events import PlanEmitted, RunStarted
from spice.kernel import strategies
from spice.kernel.config import RunConfig
from spice.kernel.roles import Traffic
from spice.kernel.strategies import Site, Strategy, register, strategy, strategy_names
from spice.runtime.recording import load_recording
from spice.runtime.replay import replay
from spice.runtime.simulation import simulate
from spice.traffic.stap.component import StapTraffic
from spice.traffic.stap.strategy import layout_of


def test_the_built_in_strategies_are_found_by_entry_point() -> None:
    assert {"stap", "fpsp-sq", "fpsp-dq"} <= set(strategy_names())
    assert strategy("stap").stepped and strategy("stap").queues == "static"
    assert not strategy("fpsp-sq").stepped and strategy("fpsp-sq").rescues
    assert strategy("fpsp-dq").queues == "dynamic" and strategy("fpsp-dq").queue_points


def test_an_unknown_strategy_is_a_usage_error_naming_the_known_ones() -> None:
    with pytest.raises(UsageError, match=r"--strategy 'astar': expected one of .*stap"):
        strategy("astar")
    with pytest.raises(UsageError, match="astar"):
        RunConfig(strategy="astar").check()


def _no_spacing(site: Site) -> Traffic:
    return StapTraffic(layout_of(site), spacing=False)


#: A strategy that is one module (here: these lines) and one registration.
FREE = Strategy(
    name="stap-free",
    summary="STAP without the rule against following into a cell just left",
    traffic=_no_spacing,
    planners={"stap": "steps"},
)


@pytest.fixture
def registered() -> Iterator[Strategy]:
    register(FREE)
    yield FREE
    del strategies._REGISTERED[FREE.name]


def test_a_registered_strategy_runs_replays_and_keeps_the_invariants(
    registered: Strategy, tmp_path: Path
) -> None:
    assert "stap-free" in strategy_names()
    path = tmp_path / "free.mcap"
    simulate(RunConfig(strategy="stap-free", carriers=3, duration_s=90.0, seed=2), path)
    recording = load_recording(path)
    header = recording.header
    assert isinstance(header, RunStarted) and header.strategy == "stap-free"
    assert any(isinstance(e, PlanEmitted) for e in recording.events)
    assert replay(recording).complete
    # Without the spacing rule, a plan may follow into a cell just left: the oracle,
    # which checks the rule, may find that, and only that.
    kinds = {v.detail.split()[0] for v in check_log(path) if v.invariant == "plans"}
    assert kinds <= {"spacing"}
    assert not [v for v in check_log(path) if v.invariant != "plans"]


def test_a_name_is_registered_once(registered: Strategy) -> None:
    register(FREE)  # the same strategy again: no harm
    with pytest.raises(TypeError, match="registered already"):
        other = Strategy(name="stap-free", summary="", traffic=_no_spacing, planners={"x": "path"})
        register(other)


def test_a_strategy_is_checked_when_it_is_made() -> None:
    with pytest.raises(TypeError, match="names no planner"):
        Strategy(name="none", summary="", traffic=_no_spacing, planners={})
    with pytest.raises(TypeError, match="dynamic queues need"):
        Strategy(
            name="q", summary="", traffic=_no_spacing, planners={"q": "path"}, queues="dynamic"
        )
