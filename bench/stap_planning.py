"""Benchmark: STAP planning time per agent (report, section 4.4.5).

The report's Python planner took about 50 ms per agent for 100 agents to
random goals on an open 64 x 64 grid. This plans that scenario (seeded), one
agent after another, each plan committed before the next, and prints ms per
plan; then the same on a 19 x 13 lab-like grid with 5 and 20 agents, and a
lifelong run on the lab grid (new goal on arrival, `advance` every step).
Then the rolling-horizon planner for large fleets (`spice.traffic.stap.rolling`,
issue 18) moves 100, 400 and 1000 agents on the open 64 x 64 grid to random
goals: ok is how many stand on their goal at the end, mean the planning time
per agent in ms (the whole solve over the agents), soc/lb the sum of costs
over its lower bound (each agent's shortest path). Every scenario is checked
with the independent oracle.

    .venv/bin/python bench/stap_planning.py [--seed N] [--repeat R]
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Callable

import numpy as np
import numpy.typing as npt

from spice.traffic import Plan, conflicts
from spice.traffic.stap import Grid, Token, plan
from spice.traffic.stap.rolling import solve_rolling


def open_grid(size: int = 64) -> npt.NDArray[np.bool_]:
    """An obstacle-free square grid."""
    return np.zeros((size, size), dtype=bool)


def lab_grid() -> npt.NDArray[np.bool_]:
    """A 19 x 13 cell lab floor (0.5 m cells) with walls and four workstations."""
    blocked = np.zeros((13, 19), dtype=bool)
    blocked[0, :] = blocked[-1, :] = blocked[:, 0] = blocked[:, -1] = True
    for row, col in ((3, 3), (3, 11), (8, 3), (8, 11)):  # 2 x 5 cell workstations
        blocked[row : row + 2, col : col + 5] = True
    return blocked


def distinct_cells(
    rng: np.random.Generator, blocked: npt.NDArray[np.bool_], count: int
) -> list[tuple[int, int]]:
    """`count` distinct free cells drawn from `rng`."""
    free = np.argwhere(~blocked)
    picks = rng.choice(len(free), size=count, replace=False)
    return [(int(free[k][0]), int(free[k][1])) for k in picks]


def one_shot(blocked: npt.NDArray[np.bool_], agents: int, seed: int) -> dict[str, float]:
    """Plan `agents` agents one after another at t=0; timing per plan() call."""
    rng = np.random.default_rng(seed)
    cells = distinct_cells(rng, blocked, 2 * agents)
    starts, goals = cells[:agents], cells[agents:]
    token = Token(Grid(blocked))
    names = [f"agent{k:03d}" for k in range(agents)]
    for name, start in zip(names, starts, strict=True):
        token.join(name, start)
    times, plans = [], []
    for name, start, goal in zip(names, starts, goals, strict=True):
        t = time.perf_counter()
        result = plan(token, name, start, goal, 0)
        times.append(time.perf_counter() - t)
        if result is not None:
            token.commit(result)
            plans.append(result)
    return _summary(times, plans, blocked, dict(zip(names, starts, strict=True)))


def lifelong(
    blocked: npt.NDArray[np.bool_], agents: int, steps: int, seed: int
) -> dict[str, float]:
    """Each agent gets a new random goal on arrival; failed plans retry next step."""
    rng = np.random.default_rng(seed)
    free = [(int(r), int(c)) for r, c in np.argwhere(~blocked)]
    starts = distinct_cells(rng, blocked, agents)
    token = Token(Grid(blocked))
    names = [f"agent{k:03d}" for k in range(agents)]
    for name, start in zip(names, starts, strict=True):
        token.join(name, start)
    times, plans, peak = [], [], 0
    for now in range(steps):
        token.advance(now)
        for name in names:
            if token.plan_of(name) is not None:
                continue
            taken = {token.goal_of(other) for other in names}
            goal = free[int(rng.integers(len(free)))]
            if goal in taken:
                continue
            t = time.perf_counter()
            result = plan(token, name, token.position(name, now), goal, now)
            times.append(time.perf_counter() - t)
            if result is not None:
                token.commit(result)
                plans.append(result)
        peak = max(peak, token.reservation_count)
    summary = _summary(times, plans, blocked, dict(zip(names, starts, strict=True)))
    summary["peak_reservations"] = peak
    return summary


def rolling(agents: int, seed: int) -> dict[str, float]:
    """`agents` agents from random starts to random goals on the open grid, rolling horizon."""
    blocked = open_grid()
    cells = distinct_cells(np.random.default_rng(seed), blocked, 2 * agents)
    result = solve_rolling(blocked, cells[:agents], cells[agents:])
    return {
        "plans": agents,
        "ok": result.reached,
        "mean": 1e3 * result.seconds / agents,
        "steps": result.steps,
        "soc_lb": result.sum_of_costs / max(result.lower_bound, 1),
        "fallbacks": result.fallbacks,
        "conflicts": len(conflicts(result.plans, blocked=blocked)),
    }


def _summary(
    times: list[float],
    plans: list[Plan],
    blocked: npt.NDArray[np.bool_],
    starts: dict[str, tuple[int, int]],
) -> dict[str, float]:
    ms = sorted(1e3 * t for t in times)
    bad = conflicts(plans, starts, blocked)
    return {
        "plans": len(ms),
        "ok": len(plans),
        "mean": statistics.fmean(ms),
        "p50": ms[len(ms) // 2],
        "p95": ms[min(len(ms) - 1, round(0.95 * (len(ms) - 1)))],
        "max": ms[-1],
        "conflicts": len(bad),
    }


def main() -> None:
    """Run every scenario `--repeat` times and print one line per run."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=2023)
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    scenarios: list[tuple[str, Callable[[int], dict[str, float]]]] = [
        ("open 64x64, 100 agents", lambda s: one_shot(open_grid(), 100, s)),
        ("lab 19x13, 5 agents", lambda s: one_shot(lab_grid(), 5, s)),
        ("lab 19x13, 20 agents", lambda s: one_shot(lab_grid(), 20, s)),
        ("lab 19x13, 20 agents lifelong 1000 steps", lambda s: lifelong(lab_grid(), 20, 1000, s)),
    ]
    print("ms per plan() call; ok = plans found; conflicts from spice.traffic.conflicts")
    for label, run in scenarios:
        for r in range(args.repeat):
            f = run(args.seed + r)
            extra = (
                f" peak_reservations={f['peak_reservations']:.0f}"
                if "peak_reservations" in f
                else ""
            )
            print(
                f"{label:42s} seed={args.seed + r} plans={f['plans']:.0f} ok={f['ok']:.0f} "
                f"mean={f['mean']:.3f} p50={f['p50']:.3f} p95={f['p95']:.3f} max={f['max']:.3f} "
                f"conflicts={f['conflicts']:.0f}{extra}"
            )
    solve_rolling(open_grid(8), [(0, 0)], [(7, 7)])  # compile (or load) the kernels
    print("rolling horizon: ok = agents at their goal; mean = planning ms per agent")
    for agents in (100, 400, 1000):
        for r in range(args.repeat):
            f = rolling(agents, args.seed + r)
            print(
                f"{f'open 64x64, {agents} agents':42s} seed={args.seed + r} "
                f"plans={f['plans']:.0f} ok={f['ok']:.0f} mean={f['mean']:.3f} "
                f"steps={f['steps']:.0f} soc/lb={f['soc_lb']:.3f} "
                f"fallbacks={f['fallbacks']:.0f} conflicts={f['conflicts']:.0f}"
            )


if __name__ == "__main__":
    main()
