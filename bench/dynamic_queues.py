"""Benchmark: dynamic queue point updates (report 3.5, 4.5.2), microseconds per update.

The live system updates the 12 queue points of the lab (4 workstations x 3)
at 3 Hz for a 10-minute run: 1,800 updates of all 12 points. Each update here
moves all 12 points once (dt = 1/3 s), two ways: `QueueField.step` for each
workstation in turn, and `QueueFloor.step` for all at once (the same result,
checked). 5 carriers and their planned paths change every update; a path is a
grid planner's kind, a pose at every 0.05 m cell centre, slanted legs as
staircases (the worst case for dropping the poses inside straight runs).
Typical: from a random free cell to a random workstation's entry (5 to 140
poses). --heavy: through three random free cells, covering the floor (about
100 to 300 poses each). Target: well under 1 ms per point and update, so that
the dynamic queues cost about 1 s of a whole run.

    .venv/bin/python bench/dynamic_queues.py [--seed N] [--updates U] [--repeat R] [--heavy]
"""

from __future__ import annotations

import argparse
import itertools
import statistics
import time

import numpy as np
import numpy.typing as npt

from spice.floor import Pose2D
from spice.scenario import load_scenario
from spice.traffic.queues.dynamic import QueueField, QueueFloor, scenario_queue_floor

CARRIERS = 5
RATE = 3.0  # Hz, report 4.5.2
RUN_UPDATES = 1800  # 10 minutes at 3 Hz
FloatArray = npt.NDArray[np.float64]


def free_cells(field: QueueField, rng: np.random.Generator, count: int) -> npt.NDArray[np.int64]:
    """`count` random valid cells of `field` as (ix, iy) rows."""
    iy, ix = np.nonzero(np.isfinite(field.static))
    pick = rng.choice(len(ix), size=count)
    return np.column_stack([ix[pick], iy[pick]])


def grid_path(field: QueueField, waypoints: npt.NDArray[np.int64]) -> FloatArray:
    """An 8-connected path of cell centres through `waypoints`, a grid planner's kind.

    Each leg is the rounded straight line between its ends, so a slanted leg is a
    staircase of straight and diagonal steps: a turn every few cells, the
    hardest case for dropping the poses inside straight runs.
    """
    cells = []
    for a, b in itertools.pairwise(waypoints):
        n = max(1, int(np.abs(b - a).max()))
        t = np.arange(n)[:, None] / n
        cells.append(np.rint(a + t * (b - a)).astype(np.int64))
    cells.append(waypoints[-1:])
    ix, iy = np.concatenate(cells).T
    x, y = field.cell_to_world(ix, iy)
    return np.column_stack([x, y])


def traffic(
    fields: list[QueueField], rng: np.random.Generator, updates: int, heavy: bool
) -> list[tuple[FloatArray, list[FloatArray]]]:
    """Carrier positions and paths for each update, drawn before timing.

    Typical: each carrier's plan runs from where it is to a random workstation's
    entry. Heavy: through three random free cells, so paths cover the floor.
    """
    field = fields[0]
    entries = np.array([field.world_to_cell(f.entry.x, f.entry.y) for f in fields])
    frames = []
    for _ in range(updates):
        paths = []
        for _ in range(CARRIERS):
            if heavy:
                waypoints = free_cells(field, rng, 3)
            else:
                waypoints = np.vstack([free_cells(field, rng, 1), entries[rng.integers(4)]])
            paths.append(grid_path(field, waypoints))
        carriers = np.array([path[0] for path in paths])
        frames.append((carriers, paths))
    return frames


Frames = list[tuple[FloatArray, list[FloatArray]]]
Queues = dict[str, tuple[Pose2D, ...]]


def run_fields(floor: QueueFloor, frames: Frames) -> tuple[list[float], Queues]:
    """Seconds per update, stepping each workstation's `QueueField` in turn."""
    points = floor.initial_points()
    times = []
    for carriers, paths in frames:
        start = time.perf_counter()
        for name, field in floor.fields.items():
            others = [(p.x, p.y) for other, pts in points.items() if other != name for p in pts]
            points[name] = field.step(points[name], 1.0 / RATE, carriers, paths, others=others)
        times.append(time.perf_counter() - start)
    return times, points


def run_floor(floor: QueueFloor, frames: Frames) -> tuple[list[float], Queues]:
    """Seconds per update, stepping all workstations at once with `QueueFloor.step`."""
    points = floor.initial_points()
    times = []
    for carriers, paths in frames:
        ids = [f"polybot{k + 1:02d}" for k in range(len(carriers))]
        start = time.perf_counter()
        by_id = dict(zip(ids, (tuple(c) for c in carriers), strict=True))
        points = floor.step(points, 1.0 / RATE, by_id, dict(zip(ids, paths, strict=True)))
        times.append(time.perf_counter() - start)
    return times, points


def report(label: str, times: list[float], count: int) -> None:
    """Print the timing of one way of stepping."""
    mean = statistics.fmean(times)
    p95 = float(np.percentile(times, 95))
    print(
        f"{label}: per update of {count} points mean {mean * 1e6:.0f} us, p50 "
        f"{statistics.median(times) * 1e6:.0f} us, p95 {p95 * 1e6:.0f} us; per point "
        f"{mean / count * 1e6:.1f} us; a 10-minute run ({RUN_UPDATES} updates) "
        f"{mean * RUN_UPDATES:.2f} s"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=2023)
    parser.add_argument("--updates", type=int, default=RUN_UPDATES)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--heavy", action="store_true", help="paths through 3 random cells")
    args = parser.parse_args()
    scenario = load_scenario("lab")
    start = time.perf_counter()
    floor = scenario_queue_floor(scenario)
    build = time.perf_counter() - start
    count = sum(len(field.home) for field in floor.fields.values())
    rng = np.random.default_rng(args.seed)
    frames = traffic(list(floor.fields.values()), rng, args.updates, args.heavy)
    poses = [len(path) for _, paths in frames for path in paths]
    print(
        f"lab: {len(floor.fields)} workstations, {count} queue points, {CARRIERS} carriers, "
        f"paths of {min(poses)} to {max(poses)} poses ({'heavy' if args.heavy else 'typical'}); "
        f"fields built in {build * 1e3:.1f} ms; best of {args.repeat}, {args.updates} updates"
    )
    finals = []
    for label, runner in (("QueueField.step x 4", run_fields), ("QueueFloor.step", run_floor)):
        best: list[float] | None = None
        for _ in range(args.repeat):
            times, final = runner(floor, frames)
            best = times if best is None or sum(times) < sum(best) else best
        assert best is not None
        report(label, best, count)
        finals.append(final)
    same = finals[0] == finals[1]
    print(f"both ways end with the same points: {same}")
    for name, pts in finals[1].items():
        print(f"  {name}: " + ", ".join(f"({p.x:.2f}, {p.y:.2f})" for p in pts))


if __name__ == "__main__":
    main()
