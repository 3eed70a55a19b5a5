"""What the lab profile costs: 5-carrier runs of each strategy, ideal and lab, side by side.

    .venv/bin/python bench/profile_speed.py [--rounds 5] [--carriers 5] [--duration 600]

Each round simulates every strategy with both profiles, alternating which
goes first, in this process after a warm-up run; the best of the rounds and
the ratio lab / ideal are printed (the budget is 1.3x).
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from spice.kernel.config import RunConfig
from spice.kernel.strategies import strategy_names
from spice.runtime.simulation import simulate


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--carriers", type=int, default=5)
    parser.add_argument("--duration", type=float, default=600.0)
    args = parser.parse_args()
    best: dict[tuple[str, str], float] = {}
    with tempfile.TemporaryDirectory() as tmp:
        simulate(RunConfig(carriers=2, duration_s=10.0), Path(tmp) / "warm.mcap")
        for round_ in range(args.rounds):
            for name in strategy_names():
                profiles = ("ideal", "lab") if round_ % 2 == 0 else ("lab", "ideal")
                for profile in profiles:
                    config = RunConfig(
                        strategy=name,
                        carriers=args.carriers,
                        duration_s=args.duration,
                        seed=1,
                        profile=profile,
                    )
                    started = time.perf_counter()
                    simulate(config, Path(tmp) / "run.mcap", overwrite=True)
                    wall = time.perf_counter() - started
                    key = (name, profile)
                    best[key] = min(best.get(key, wall), wall)
    print(f"{'strategy':<10} {'ideal s':>8} {'lab s':>8} {'lab/ideal':>9}")
    for name in strategy_names():
        ideal, lab = best[name, "ideal"], best[name, "lab"]
        print(f"{name:<10} {ideal:>8.2f} {lab:>8.2f} {lab / ideal:>9.2f}")


if __name__ == "__main__":
    main()
