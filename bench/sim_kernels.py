"""Benchmark: the simulator's pure kernels (`spice.sim`), in microseconds per call.

The Simulator calls `track`, `step`, a noise draw, the static checks and
`resolve` once per carrier and tick (10 ticks per second of run time), and
`carrier_pairs_in_contact` once per tick. Targets: a 10-minute run with 5
carriers (30,000 carrier-steps) well under 0.5 s for all of that, with 50
carriers (300,000 carrier-steps) under about 10 s. The kernels are timed one
by one, then together in a closed loop (STAP controller driving to random
goals, slip noise, grid and workstation checks, contacts resolved against the
neighbours found once per tick) on the lab map for 5 and 20 carriers and on a
20 m x 20 m walled floor for 50.

    .venv/bin/python bench/sim_kernels.py [--seed N] [--repeat R] [--minutes M]
"""

from __future__ import annotations

import argparse
import functools
import math
import time
import timeit
from collections.abc import Callable
from pathlib import Path

import numpy as np
import numpy.typing as npt

from spice.floor import load_map
from spice.floor.discs import disc_hits_grid, disc_hits_polygon
from spice.sim import (
    BodyState,
    NoiseSource,
    StaticWorld,
    can_escape,
    carrier_pairs_in_contact,
    relative_speed,
    resolve,
    step,
    stream_id,
    track,
)

R = 0.22
DT = 0.1
RES = 0.05  # both floors: 0.05 m cells from (0, 0), like the lab map
LAB = Path(__file__).resolve().parents[1] / "fixtures" / "maps" / "a4_lab.yaml"


def per_call(fn: Callable[[], object], repeat: int, number: int = 20_000) -> float:
    """Best of `repeat` runs, microseconds per call."""
    return min(timeit.repeat(fn, number=number, repeat=repeat)) / number * 1e6


def station(cx: float, cy: float, yaw: float = 0.0) -> npt.NDArray[np.float64]:
    """A 1 m x 1 m workstation footprint (report 4.5.1) as 4 corners."""
    c, s = math.cos(yaw), math.sin(yaw)
    half = ((0.5, 0.5), (-0.5, 0.5), (-0.5, -0.5), (0.5, -0.5))
    return np.array([(cx + c * a - s * b, cy + s * a + c * b) for a, b in half])


def kernels(repeat: int, seed: int) -> None:
    lab = load_map(LAB)
    blocked = lab.data != 0
    res, origin = lab.resolution, lab.origin
    s = BodyState(4.0, 2.0, 0.3, 0.3, 0.4)
    noise = NoiseSource(seed, (stream_id("sim.slip"), 0), (0.02, 0.01))
    ticks = iter(range(10**9))
    corners = station(2.5, 2.5, 0.4)
    listed = corners.tolist()
    world = StaticWorld(blocked, res, origin, R, [corners])
    rng = np.random.default_rng(seed)
    others = [(4.3, 2.2), (3.0, 1.0), (6.0, 3.0)]
    cases: list[tuple[str, Callable[[], object]]] = [
        ("step", lambda: step(s, 0.4, 0.5, DT, slip=(0.01, -0.005))),
        ("track (case B)", lambda: track(0.0, 0.0, 0.1, 2.0, 0.3, 1.5)),
        ("NoiseSource.draw (amortised)", lambda: noise.draw(next(ticks))),
        ("disc_hits_grid, open floor", lambda: disc_hits_grid(4.0, 2.0, R, blocked, res, origin)),
        (
            "disc_hits_grid, touching a wall",
            lambda: disc_hits_grid(0.5, 0.3, R, blocked, res, origin),
        ),
        ("disc_hits_polygon (4 corners, array)", lambda: disc_hits_polygon(4.0, 2.0, R, corners)),
        ("disc_hits_polygon (4 corners, list)", lambda: disc_hits_polygon(4.0, 2.0, R, listed)),
        ("StaticWorld.hits, open floor", lambda: world.hits(4.0, 2.0)),
        ("StaticWorld.hits, touching a wall", lambda: world.hits(0.5, 0.3)),
        ("resolve, 3 neighbours", lambda: resolve(s, s, others, R)),
        ("can_escape", lambda: can_escape(s, (4.3, 2.2), R)),
        ("relative_speed", lambda: relative_speed(s, s)),
    ]
    rows = [(name, per_call(fn, repeat)) for name, fn in cases]
    for n in (5, 20, 50):
        xs: list[float] = rng.uniform(0, 9, n).tolist()
        ys: list[float] = rng.uniform(0, 6, n).tolist()
        pairs = functools.partial(carrier_pairs_in_contact, xs, ys, R)
        rows.append((f"carrier_pairs_in_contact, {n} carriers", per_call(pairs, repeat, 5_000)))
    width = max(len(name) for name, _ in rows)
    print("kernel".ljust(width), "  us/call")
    for name, us in rows:
        print(name.ljust(width), f"{us:9.2f}")


def free_spot(
    rng: np.random.Generator, world: StaticWorld, taken: list[tuple[float, float]]
) -> tuple[float, float]:
    """A position where a carrier touches neither the world nor the carriers in `taken`."""
    while True:
        x, y = rng.uniform(0, world.width * RES), rng.uniform(0, world.height * RES)
        clear = all((x - a) ** 2 + (y - b) ** 2 >= (2.2 * R) ** 2 for a, b in taken)
        if clear and not world.hits(x, y):
            return x, y


def closed_loop(
    blocked: npt.NDArray[np.bool_],
    stations: list[npt.NDArray[np.float64]],
    n: int,
    ticks: int,
    seed: int,
    precompiled: bool,
) -> tuple[float, int]:
    """Seconds for `ticks` ticks of `n` carriers; and how many moves were refused.

    The static check is `StaticWorld.hits` when `precompiled`, else
    `disc_hits_grid` and `disc_hits_polygon` from scratch. A carrier refused
    for 2 s gets a new goal, standing in for the planner that would replan.
    """
    world = StaticWorld(blocked, RES, (0.0, 0.0), R, stations)
    corners = [c.tolist() for c in stations]
    rng = np.random.default_rng(seed)
    spots: list[tuple[float, float]] = []
    for _ in range(n):
        spots.append(free_spot(rng, world, spots))
    states = [BodyState(x, y, rng.uniform(-math.pi, math.pi)) for x, y in spots]
    goals = [free_spot(rng, world, []) for _ in range(n)]
    noises = [NoiseSource(seed, (stream_id("sim.slip"), k), (0.02, 0.01)) for k in range(n)]
    stuck = [0] * n
    refused = 0
    start = time.perf_counter()
    for tick in range(ticks):
        xs, ys = [s.x for s in states], [s.y for s in states]
        near: list[list[int]] = [[] for _ in range(n)]
        for i, j in carrier_pairs_in_contact(xs, ys, R + 0.05):  # within 0.1 m of contact
            near[i].append(j)
            near[j].append(i)
        moved = []
        for k, s in enumerate(states):
            gx, gy = goals[k]
            if (s.x - gx) ** 2 + (s.y - gy) ** 2 < 0.01 or stuck[k] >= 20:
                goals[k] = gx, gy = free_spot(rng, world, [])
                stuck[k] = 0
            v, omega = track(s.x, s.y, s.theta, gx, gy, None)
            p = step(s, v, omega, DT, slip=noises[k].draw(tick))
            if precompiled:
                hit = world.hits(p.x, p.y)
            else:
                hit = disc_hits_grid(p.x, p.y, R, blocked, RES, (0.0, 0.0)) or any(
                    disc_hits_polygon(p.x, p.y, R, c) for c in corners
                )
            outcome = resolve(s, p, [(xs[j], ys[j]) for j in near[k]], R, hit)
            stuck[k] = stuck[k] + 1 if outcome.blocked else 0
            refused += outcome.blocked
            moved.append(outcome.state)
        states = moved
    return time.perf_counter() - start, refused


def walled_floor(width_m: float, height_m: float) -> npt.NDArray[np.bool_]:
    blocked = np.zeros((round(height_m / 0.05), round(width_m / 0.05)), dtype=bool)
    blocked[:2, :] = blocked[-2:, :] = blocked[:, :2] = blocked[:, -2:] = True
    return blocked


def loops(repeat: int, seed: int, minutes: float) -> None:
    lab = load_map(LAB)
    ticks = round(minutes * 60 / DT)
    lab_stations = [station(2.0, 2.0), station(7.0, 2.0), station(2.0, 4.5), station(7.0, 4.5)]
    big_stations = [station(4.0 + 4.0 * i, 4.0 + 4.0 * j) for i in range(4) for j in range(4)]
    cases = [
        ("lab", lab.data != 0, lab_stations, 5),
        ("lab", lab.data != 0, lab_stations, 20),
        ("20 m x 20 m", walled_floor(20.0, 20.0), big_stations, 50),
    ]
    print(f"\nclosed loop, {minutes:g} min of run time ({ticks} ticks), best of {repeat}")
    print("floor        carriers  static check   carrier-steps  wall s  us/step  refused moves")
    for name, blocked, stations, n in cases:
        for precompiled in (True, False):
            runs = [
                closed_loop(blocked, stations, n, ticks, seed, precompiled) for _ in range(repeat)
            ]
            best, refused = min(runs)
            steps, how = n * ticks, "StaticWorld" if precompiled else "from scratch"
            print(
                f"{name:12s} {n:8d}  {how:12s} {steps:14,d} {best:7.3f} "
                f"{best / steps * 1e6:8.2f} {refused:14,d}"
            )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=2023)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--minutes", type=float, default=10.0)
    args = parser.parse_args()
    kernels(args.repeat, args.seed)
    loops(args.repeat, args.seed, args.minutes)


if __name__ == "__main__":
    main()
