"""An order stream: products arriving over time in a mix, instead of an endless cycle.

The lab's task allocator gave every ready carrier the next of the four variants
in a fixed cycle (report 4.4.2): an order book that never runs dry, in equal
parts. A factory gets orders: `[orders]` in a scenario file makes them arrive
as a Poisson process of `rate_per_min` orders a minute, each order's variant
drawn with the weights of `mix` (variant name -> weight)::

    [orders]
    rate_per_min = 4.0
    mix = { "lid+back_cover" = 2.0, "lid+fuses+drill+back_cover" = 1.0 }

The task allocator then hands the orders out oldest first, one per ready
carrier on its 10 s timer, and a carrier with no order waits. Order k's
arrival and variant are pure functions of the run's seed and k
(`OrderStream.arrival_gap_ns`, `OrderStream.variant_of`), so a replay derives
them again; each arrival is logged (`OrderReceived`) and the task made of it
has the order's number as its task id, so SQL can join an order to its task.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from spice.errors import ConfigError
from spice.production.products import VARIANTS
from spice.scenario import OrderSpec
from spice.sim.noise import NoiseSource, stream_id

__all__ = ["OrderStream"]


@dataclass(frozen=True, slots=True)
class OrderStream:
    """Orders arriving at `rate_per_min` a minute, in the proportions of `mix`."""

    rate_per_min: float
    mix: tuple[tuple[str, float], ...] = tuple((name, 1.0) for name in VARIANTS)
    """(variant, weight), in the order of `VARIANTS`; weights sum to more than 0."""

    @classmethod
    def of(cls, spec: OrderSpec, where: str) -> OrderStream:
        """The stream a scenario's `[orders]` describes; ConfigError naming `where` (the
        scenario file) for a variant that does not exist."""
        if spec.mix is None:
            return cls(spec.rate_per_min)
        given = dict(spec.mix)
        for name in given:
            if name not in VARIANTS:
                known = ", ".join(VARIANTS)
                raise ConfigError(
                    f"{where}: orders.mix.{name}: is not a variant (expected one of {known})"
                )
        return cls(spec.rate_per_min, tuple((n, given.get(n, 0.0)) for n in VARIANTS))

    def source(self, seed: int) -> NoiseSource:
        """The draws of a run's orders: a gap and a variant per order."""
        return NoiseSource(seed, stream_id("production.orders"), (1.0, 1.0))

    def arrival_gap_ns(self, draws: NoiseSource, k: int, period_ns: int) -> int:
        """The time from order k - 1 to order k (from the start for k = 0), exponential,
        rounded up to whole control periods (at least one)."""
        u, _ = draws.uniform(k)
        seconds = -math.log(u) * 60.0 / self.rate_per_min
        return max(1, math.ceil(seconds * 1e9 / period_ns)) * period_ns

    def variant_of(self, draws: NoiseSource, k: int) -> str:
        """The variant of order k, drawn by the weights of `mix`."""
        _, u = draws.uniform(k)
        total = sum(w for _, w in self.mix)
        point, acc = u * total, 0.0
        for name, weight in self.mix:
            acc += weight
            if point < acc:
                return name
        return next(name for name, w in reversed(self.mix) if w > 0)
