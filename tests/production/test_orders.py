"""An order stream: Poisson arrivals in a mix, handed out oldest first, replayed exactly."""

from __future__ import annotations

from pathlib import Path

import pytest

from spice.errors import ConfigError
from spice.events import OrderReceived, TaskAssigned
from spice.floor.generate import WarehouseSpec, warehouse, write_floor
from spice.kernel.config import RunConfig
from spice.log import LogReader
from spice.production.orders import OrderStream
from spice.production.products import VARIANTS
from spice.runtime.replay import replay
from spice.runtime.simulation import simulate
from spice.scenario import OrderSpec, load_scenario

_PERIOD = 100_000_000


def test_arrivals_come_at_the_rate_and_variants_in_the_mix() -> None:
    names = list(VARIANTS)
    stream = OrderStream.of(OrderSpec(6.0, ((names[0], 3.0), (names[3], 1.0))), "x.toml")
    draws = stream.source(11)
    gaps = [stream.arrival_gap_ns(draws, k, _PERIOD) for k in range(4000)]
    assert all(g >= _PERIOD and g % _PERIOD == 0 for g in gaps)
    mean_s = sum(gaps) / len(gaps) / 1e9
    assert mean_s == pytest.approx(10.0 + 0.05, rel=0.05)  # 60 / 6 s, plus rounding up
    kinds = [stream.variant_of(draws, k) for k in range(4000)]
    assert set(kinds) == {names[0], names[3]}
    assert kinds.count(names[0]) / len(kinds) == pytest.approx(0.75, abs=0.03)
    again = stream.source(11)
    assert [stream.arrival_gap_ns(again, k, _PERIOD) for k in range(50)] == gaps[:50]


def _orders_floor(tmp_path: Path, text: str = "") -> Path:
    path = write_floor(warehouse(WarehouseSpec(width_m=20.0, stations_per_type=2, carriers=10,
                                               orders_per_min=6.0)), tmp_path)  # fmt: skip
    if text:
        path.write_text(path.read_text().replace("rate_per_min = 6.0", text))
    return path


def test_a_run_hands_out_the_orders_that_arrived_oldest_first_and_replays(tmp_path: Path) -> None:
    scenario = _orders_floor(tmp_path)
    log = tmp_path / "run.mcap"
    simulate(RunConfig(scenario=str(scenario), duration_s=240.0), log, scene=False)
    with LogReader(log) as reader:
        events = [e for e in reader.events() if isinstance(e, OrderReceived | TaskAssigned)]
    orders = {e.order_id: e for e in events if isinstance(e, OrderReceived)}
    tasks = [e for e in events if isinstance(e, TaskAssigned)]
    assert len(orders) >= 20 and tasks
    assert sorted(orders) == list(range(len(orders)))
    for task in tasks:  # each task is an order that had come in, with its variant
        order = orders[task.task_id]
        assert order.t_ns < task.t_ns and order.variant == task.variant
        assert task.stages == VARIANTS[task.variant]
    assert [t.task_id for t in tasks] == sorted(t.task_id for t in tasks)
    assert replay(log).complete


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("rate_per_min = 0", "orders.rate_per_min: 0 is not 0 < rate <= 10000 a minute."),
        ('rate_per_min = 2\nmix = { "lid" = 1 }', "orders.mix.lid: is not a variant"),
        ('rate_per_min = 2\nmix = { "lid+back_cover" = -1 }', "is not a weight >= 0."),
        ('rate_per_min = 2\nmix = { "lid+back_cover" = 0 }', "orders.mix: needs a variant"),
        ("rate = 2", "orders.rate: is not a known key"),
    ],
)
def test_a_bad_order_stream_is_one_line_naming_the_field(
    tmp_path: Path, text: str, message: str
) -> None:
    scenario = _orders_floor(tmp_path, text)
    with pytest.raises(ConfigError) as caught:
        load_scenario(str(scenario))
        simulate(RunConfig(scenario=str(scenario), duration_s=5.0), tmp_path / "r.mcap")
    assert message in str(caught.value) and "warehouse.toml" in str(caught.value)
    assert "\n" not in str(caught.value)
