"""Only `apply` handlers change state: `react` handlers and `tick` change memos at most.

The contract of `spice.kernel.component`, checked on whole runs of every
strategy: each component's state (its attributes but the memos it declares)
is pickled before and after every `react` handler and `tick` call and must
come out the same; and dropping every memo before every such call
(`forget()`) leaves every decision of the run as it was.
"""

from __future__ import annotations

import copyreg
import io
import pickle
from collections.abc import Callable, Iterator
from types import MappingProxyType
from typing import Any

import msgspec
import pytest

from spice.events import Event
from spice.kernel.component import Component
from spice.kernel.config import RunConfig
from spice.kernel.loop import Loop
from spice.kernel.strategies import strategy_names
from spice.runtime.assemble import System, assemble
from spice.runtime.recording import load_recording
from spice.runtime.resume import counterfactual_system
from spice.runtime.simulation import run_header, simulate
from spice.scenario import load_scenario

#: Attributes whose pickle is larger than this are checked once, at the end (the floor).
_LARGE = 64 * 1024


class _Pickler(pickle.Pickler):
    dispatch_table = copyreg.dispatch_table.copy()
    dispatch_table[MappingProxyType] = lambda m: (dict, (dict(m),))


def _dump(value: Any) -> bytes:
    buffer = io.BytesIO()
    _Pickler(buffer, protocol=pickle.HIGHEST_PROTOCOL).dump(value)
    return buffer.getvalue()


class Guard:
    """Wraps every `react` handler and `tick` of a system's components with a check."""

    def __init__(self, components: list[Component]) -> None:
        self.components = components
        self.large = {
            (i, name): data
            for i, c in enumerate(components)
            for name, value in c.state().items()
            if len(data := _dump(value)) > _LARGE
        }
        self.calls = 0
        self.wrapped: set[tuple[int, str]] = set()
        for i, c in enumerate(components):
            if type(c).tick is not Component.tick:
                c.tick = self._wrap(i, "tick", c.tick)  # type: ignore[method-assign]
            for names in type(c)._reactors.values():
                for name in names:
                    setattr(c, name, self._wrap(i, name, getattr(c, name)))

    def small(self, i: int) -> bytes:
        return _dump(self._small(i))

    def _small(self, i: int) -> dict[str, Any]:
        c = self.components[i]
        skip = self.large.keys() | self.wrapped
        return {k: v for k, v in c.state().items() if (i, k) not in skip}

    def _wrap(self, i: int, name: str, call: Callable[..., Any]) -> Callable[..., Any]:
        component = self.components[i]
        self.wrapped.add((i, name))

        def checked(*args: Any) -> Any:
            before = self.small(i)
            out = call(*args)
            after = self.small(i)
            self.calls += 1
            if before != after:
                old = pickle.loads(before)
                changed = [k for k, v in self._small(i).items() if _dump(v) != _dump(old.get(k))]
                raise AssertionError(f"{type(component).__name__}.{name} changed state: {changed}")
            return out

        return checked

    def check_large(self) -> None:
        for (i, name), data in self.large.items():
            value = self.components[i].state()[name]
            assert _dump(value) == data, f"{type(self.components[i]).__name__}.{name} changed"


def _run(system: System, config: RunConfig, until_s: float) -> list[Event]:
    events: list[Event] = []
    loop = Loop(system.components, events.append, period_ns=config.period_ms * 1_000_000)
    loop.emit([run_header(config, system.site.scenario, system.site.scenario.carriers.count)])
    loop.run(lambda: round(until_s * 1e9))
    return events


@pytest.fixture(params=strategy_names())
def config(request: pytest.FixtureRequest) -> RunConfig:
    return RunConfig(strategy=request.param, carriers=5, duration_s=60.0, seed=4)


def test_react_and_tick_change_no_state(config: RunConfig) -> None:
    system = assemble(config, load_scenario(config.scenario))
    guard = Guard(system.components)
    events = _run(system, config, 100.0)
    guard.check_large()
    assert guard.calls > 4_000 and len(events) > 4_000


def test_a_counterfactual_operator_changes_no_state_either(tmp_path: Any) -> None:
    """Replaying recorded joins and faults, and rescuing as FPSP runs do."""
    config = RunConfig(strategy="fpsp-sq", carriers=5, duration_s=60.0, seed=4)
    parent = tmp_path / "parent.mcap"
    simulate(RunConfig(carriers=5, duration_s=60.0, seed=4), parent)
    recording = load_recording(parent)
    inputs = [e for e in recording.events[1:] if recording.is_input(e)]
    system = counterfactual_system(config, inputs)
    guard = Guard(system.components)
    _run(system, config, 120.0)
    guard.check_large()


def _forgetting(system: System) -> Iterator[None]:
    """Make every tick and react call of `system` start from no memos."""
    for c in system.components:
        forget = c.forget

        def wrap(call: Callable[..., Any], forget: Callable[[], None] = forget) -> Any:
            def forgetful(*args: Any) -> Any:
                forget()
                return call(*args)

            return forgetful

        if type(c).tick is not Component.tick:
            c.tick = wrap(c.tick)  # type: ignore[method-assign]
        for names in type(c)._reactors.values():
            for name in names:
                setattr(c, name, wrap(getattr(c, name)))
    yield


def test_forgetting_the_memos_changes_no_decision(config: RunConfig) -> None:
    encode = msgspec.json.encode
    plain = _run(assemble(config), config, 70.0)
    system = assemble(config)
    for _ in _forgetting(system):
        forgetful = _run(system, config, 70.0)
    assert [encode(e) for e in forgetful] == [encode(e) for e in plain]
