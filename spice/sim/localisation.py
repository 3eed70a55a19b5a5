"""Where a carrier's localisation says it is: the true pose plus a drift and the odd jump.

AMCL's estimate on the real robots was not the true pose, and what it got
wrong mattered: report 5.2.2, item 2, names its jumps as what moved robots'
perceived positions into a workstation's lethal cost. `Localiser.offset` is
that error for a carrier at a time: a drift, linear between knots drawn every
`drift_s` seconds with `drift_m` standard deviation per axis, plus a jump of
`jump_m` in a random direction in any window of `jump_s` seconds with the
chance `jumps_per_min` gives. It is a pure function of (seed, carrier, time),
drawn from counter-based streams (`spice.sim.noise`), so every component that
folds a pose sees the same estimate, in the run and in its replay, and a fork
at any time sees what the run saw.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from spice.profiles import Localisation
from spice.sim.noise import NoiseSource, stream_id

__all__ = ["Localiser"]


class Localiser:
    """The localisation error of every carrier of a run, by time."""

    def __init__(
        self, seed: int, carriers: Sequence[str], params: Localisation, period_ns: int
    ) -> None:
        self.params = params
        self.period_ns = period_ns
        self._knot = max(1, round(params.drift_s * 1e9 / period_ns))
        self._window_ticks = max(1, round(params.jump_s * 1e9 / period_ns))
        rate = params.jumps_per_min / 60.0 * params.jump_s
        self._jump_chance = 1.0 - math.exp(-rate) if params.jump_m > 0 else 0.0
        self._drift = {
            c: NoiseSource(seed, (stream_id("sim.localisation.drift"), i), (params.drift_m,) * 2)
            for i, c in enumerate(carriers)
        }
        self._jumps = {
            c: NoiseSource(seed, (stream_id("sim.localisation.jumps"), i), (1.0, 1.0))
            for i, c in enumerate(carriers)
        }
        self._tick = -1
        self._memo: dict[str, tuple[float, float]] = {}
        """The offsets of the current tick: every component folding a pose asks for them."""
        self._segment: dict[str, tuple[int, float, float, float, float]] = {}
        """Per carrier: the drift's current knot interval and its two knots."""
        self._jumped: dict[str, tuple[int, float, float]] = {}
        """Per carrier: the current jump window and its jump (0, 0 for none)."""

    def offset(self, carrier: str, t_ns: int) -> tuple[float, float]:
        """(dx, dy): what the carrier's estimate adds to its true position at `t_ns`."""
        tick = t_ns // self.period_ns
        if tick != self._tick:
            self._tick, self._memo = tick, {}
        found = self._memo.get(carrier)
        if found is None:
            found = self._memo[carrier] = self._offset(carrier, tick)
        return found

    def seen(self, carrier: str, x: float, y: float, t_ns: int) -> tuple[float, float]:
        """The position the carrier's localisation reports for a true (x, y) at `t_ns`."""
        dx, dy = self.offset(carrier, t_ns)
        return x + dx, y + dy

    def forget(self) -> None:
        """Drop what is cached (the tick's offsets, the noise blocks): a cache, not state."""
        self._tick, self._memo, self._segment, self._jumped = -1, {}, {}, {}
        for source in (*self._drift.values(), *self._jumps.values()):
            source.forget()

    def __getstate__(self) -> dict[str, object]:
        state = dict(vars(self))
        state.update(_tick=-1, _memo={}, _segment={}, _jumped={})
        return state

    def __setstate__(self, state: dict[str, object]) -> None:
        vars(self).update(state)

    def _offset(self, carrier: str, tick: int) -> tuple[float, float]:
        dx = dy = 0.0
        source = self._drift.get(carrier)
        if source is None:  # a carrier the run was not built with: no error
            return dx, dy
        if self.params.drift_m > 0:
            k, r = divmod(tick, self._knot)
            segment = self._segment.get(carrier)
            if segment is None or segment[0] != k:
                (ax, ay), (bx, by) = source.draw(k), source.draw(k + 1)
                segment = self._segment[carrier] = (k, ax, ay, bx, by)
            _, ax, ay, bx, by = segment
            w = r / self._knot
            dx, dy = ax + (bx - ax) * w, ay + (by - ay) * w
        if self._jump_chance:
            window = tick // self._window_ticks
            jump = self._jumped.get(carrier)
            if jump is None or jump[0] != window:
                jump = self._jumped[carrier] = (window, *self._jump(carrier, window))
            dx, dy = dx + jump[1], dy + jump[2]
        return dx, dy

    def _jump(self, carrier: str, window: int) -> tuple[float, float]:
        u, v = self._jumps[carrier].uniform(window)
        if u >= self._jump_chance:
            return 0.0, 0.0
        angle = 2.0 * math.pi * v
        return self.params.jump_m * math.cos(angle), self.params.jump_m * math.sin(angle)
