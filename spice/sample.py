"""A sample log of the lab floor, to exercise the log and its tools.

This is not a simulation: carriers glide around a fixed loop in the open part
of the L-shaped lab at constant speed, with no traffic management. It exists so
that `spice demo`, `spice info` and `spice events` have a realistic file to
work on (10 Hz poses of five carriers, a run header, state changes) until the
simulator of the live system writes real runs.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Iterator

from spice import __version__
from spice.events import CarrierJoined, Event, Pose, RunEnded, RunStarted, StateChanged, Version
from spice.log import LogWriter

__all__ = ["LOOP", "sample_events", "write_sample"]

_S = 1_000_000_000
#: A closed loop (world frame, metres) through the open upper band of the lab.
LOOP = ((1.0, 5.5), (8.5, 5.5), (8.5, 5.0), (1.0, 5.0))
_SPEED = 0.3  # m/s, below the PolyBot's 0.4 m/s limit


def _segments() -> list[tuple[float, float, float, float, float]]:
    out = []
    for (x0, y0), (x1, y1) in zip(LOOP, LOOP[1:] + LOOP[:1], strict=True):
        out.append((x0, y0, x1, y1, math.hypot(x1 - x0, y1 - y0)))
    return out


def _pose_on_loop(s: float) -> tuple[float, float, float]:
    segments = _segments()
    s %= sum(seg[4] for seg in segments)
    for x0, y0, x1, y1, length in segments:
        if s <= length:
            f = s / length
            return x0 + f * (x1 - x0), y0 + f * (y1 - y0), math.atan2(y1 - y0, x1 - x0)
        s -= length
    raise AssertionError("arc length beyond the loop")


def sample_events(carriers: int = 5, duration_s: float = 120.0, seed: int = 1) -> Iterator[Event]:
    """The events of the sample run in log-time order."""
    ids = [f"polybot{n + 3:02d}" for n in range(carriers)]
    total = sum(seg[4] for seg in _segments())
    config = {"carriers": carriers, "duration_s": duration_s, "kind": "sample", "loop": LOOP}
    yield RunStarted(
        t_ns=0,
        source="runtime",
        run_id=f"sample-{carriers}-{seed}",
        scenario="lab-sample",
        floor="lab",
        strategy="none",
        queues="none",
        allocator="none",
        carriers=carriers,
        seed=seed,
        duration_ns=round(duration_s * _S),
        config=json.dumps(config, sort_keys=True, separators=(",", ":")),
        versions=(Version(name="spice", version=__version__),),
    )
    offsets = {cid: n * total / carriers for n, cid in enumerate(ids)}
    for cid in ids:
        x, y, theta = _pose_on_loop(offsets[cid])
        yield CarrierJoined(t_ns=0, source="runtime", carrier=cid, x=x, y=y, theta=theta)
        yield StateChanged(t_ns=0, source=cid, old="STARTUP", new="READY_FOR_TASK")
    steps = round(duration_s * 10)
    for step in range(1, steps + 1):
        t = step * _S // 10
        for cid in ids:
            x, y, theta = _pose_on_loop(offsets[cid] + _SPEED * step / 10)
            yield Pose(t_ns=t, source="sim", carrier=cid, x=x, y=y, theta=theta)
    yield RunEnded(t_ns=steps * _S // 10, source="runtime", reason="completed")


def write_sample(
    path: str | os.PathLike[str], *, carriers: int = 5, duration_s: float = 120.0
) -> int:
    """Write the sample run to `path` (replacing it); returns the number of events."""
    with LogWriter(path, overwrite=True, flush_wall_s=None, metadata=_metadata(carriers)) as log:
        log.write_all(sample_events(carriers, duration_s))
        return log.message_count


def _metadata(carriers: int) -> dict[str, str]:
    return {
        "kind": "sample",
        "scenario": "lab-sample",
        "carriers": str(carriers),
        "inputs": "runtime",
        "spice_version": __version__,
    }
