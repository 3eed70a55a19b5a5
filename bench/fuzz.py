"""A mutation fuzz campaign over the log reader, the bag reader and the scenario parser.

    .venv/bin/python bench/fuzz.py                      # 100,000 inputs (70k/25k/5k)
    .venv/bin/python bench/fuzz.py --log 1000 --scenario 1000 --bag 100 --seed 3

Every input is a seed file mutated by a seeded random sequence of byte flips,
interesting integers written over 4- and 8-byte fields, inserted, deleted and
duplicated slices and cuts (and for scenarios, numbers swapped for nan, inf,
1e300 or -1, and lines dropped or repeated). Each is read the way a user's
command reads it: `LogReader` (topics, metadata, time range, every event);
`spice import`'s importer (a ROS 2 bag, its storage file or metadata.yaml
mutated); `load_scenario`. What passes: the input reads, or raises a
`SpiceError` (a one-line error for the user). What fails: any other
exception (its input is saved under --out), or an input taking over 1 s.
Memory: the process's peak RSS over the whole campaign less the baseline
before it, an upper bound on any one input's.

Prints the counts, the slowest input per target and the peak memory.
"""

from __future__ import annotations

import argparse
import random
import resource
import shutil
import sys
import tempfile
import time
import traceback
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from spice.errors import SpiceError
from tests.mutations import mutate

_FAULTS = b"""
[processing]
lid = 5.0
drill = 7.5

[[faults]]
carrier = "polybot02"
at_s = 60.0
kind = "disconnect"
for_s = 3.0
"""


@dataclass
class Tally:
    """What one target's inputs did."""

    inputs: int = 0
    read: int = 0
    refused: int = 0
    failed: int = 0
    slow: int = 0
    slowest_s: float = 0.0
    errors: dict[str, int] = field(default_factory=dict)


def run_target(
    name: str,
    count: int,
    make: Callable[[random.Random], Path],
    read: Callable[[Path], None],
    rng: random.Random,
    out: Path,
) -> Tally:
    """Feed `count` mutated inputs (`make` writes one and returns its path) to `read`."""
    tally = Tally()
    for i in range(count):
        path = make(rng)
        started = time.perf_counter()
        try:
            read(path)
            tally.read += 1
        except SpiceError:
            tally.refused += 1
        except Exception as err:  # the campaign's point: anything else is a finding
            tally.failed += 1
            kind = type(err).__name__
            tally.errors[kind] = tally.errors.get(kind, 0) + 1
            keep = out / f"{name}-{i}"
            if path.is_dir():
                shutil.copytree(path, keep, dirs_exist_ok=True)
            else:
                shutil.copy(path, keep)
            (out / f"{name}-{i}.txt").write_text(traceback.format_exc(), encoding="utf-8")
        took = time.perf_counter() - started
        tally.inputs += 1
        tally.slowest_s = max(tally.slowest_s, took)
        if took > 1.0:
            tally.slow += 1
        if (i + 1) % max(1, count // 10) == 0:
            print(f"  {name}: {i + 1}/{count}", file=sys.stderr, flush=True)
    return tally


def _log_seeds(work: Path) -> list[bytes]:
    from spice.events import Pose, schema_bytes
    from spice.kernel.config import RunConfig
    from spice.log import LogWriter
    from spice.runtime.simulation import simulate

    run = work / "seed-run.mcap"
    simulate(RunConfig(carriers=2, duration_s=5.0), run)
    small = work / "seed-small.mcap"
    with LogWriter(small, chunk_bytes=400, flush_wall_s=None) as log:
        for i in range(60):
            log.write(Pose(t_ns=i, source="sim", carrier="c", x=float(i), y=0.0, theta=0.0))
    from mcap.writer import Writer

    foreign = work / "seed-foreign.mcap"
    with foreign.open("wb") as f:
        writer = Writer(f, chunk_size=300, enable_crcs=False)
        writer.start()
        schema = writer.register_schema(Pose.schema_name, "jsonschema", schema_bytes(Pose))
        channel = writer.register_channel(Pose.topic, "json", schema)
        for i in range(30):
            writer.add_message(channel, i, b'{"t_ns":%d,"source":"s","carrier":"c","x":1,' % i
                               + b'"y":0,"theta":0}', i)  # fmt: skip
        writer.finish()
    blobs = [p.read_bytes() for p in (run, small, foreign)]
    return [*blobs, blobs[1][: len(blobs[1]) * 2 // 3]]  # and one cut short


def _read_log(path: Path) -> None:
    from spice.log import LogReader

    with LogReader(path) as reader:
        reader.topics()
        reader.metadata()
        reader.time_range()
        for _ in reader.events():
            pass


def _read_scenario(path: Path) -> None:
    from spice.scenario import load_scenario

    load_scenario(path)


def _read_bag(path: Path) -> None:
    from spice.ros2.importer import import_bag

    import_bag(path, path.with_name("imported.mcap"), overwrite=True)


def main() -> int:
    """Run the campaign; exit 1 if any input failed or took over 1 s."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--log", type=int, default=70_000)
    parser.add_argument("--scenario", type=int, default=25_000)
    parser.add_argument("--bag", type=int, default=5_000)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--out", type=Path, default=Path("fuzz-findings"))
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    rng = random.Random(args.seed)
    work = Path(tempfile.mkdtemp(prefix="spice-fuzz-"))
    baseline = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    started = time.perf_counter()
    tallies: dict[str, Tally] = {}
    try:
        logs = _log_seeds(work)

        def log_input(r: random.Random) -> Path:
            path = work / "input.mcap"
            path.write_bytes(mutate(r.choice(logs), r))
            return path

        data = Path(__file__).resolve().parent.parent / "spice" / "data"
        scenarios = [p.read_bytes() for p in sorted((data / "scenarios").glob("*.toml"))]
        scenarios.append(scenarios[0] + _FAULTS)
        shutil.copytree(data / "maps", work / "maps")  # the floor its `../maps/` names
        (work / "scenarios").mkdir()

        def scenario_input(r: random.Random) -> Path:
            path = work / "scenarios" / "input.toml"
            path.write_bytes(mutate(r.choice(scenarios), r, text=True))
            return path

        from tests.ros2.bags import write_bag

        bags = []
        for storage in ("sqlite3", "mcap"):
            bag = write_bag(work / f"seed-bag-{storage}", storage=storage, duration_s=8.0,
                            seed=3)  # fmt: skip
            bags.append(bag)

        def bag_input(r: random.Random) -> Path:
            seed = r.choice(bags)
            target = work / "bag"
            shutil.rmtree(target, ignore_errors=True)
            shutil.copytree(seed.path, target)
            victim = target / ("metadata.yaml" if r.random() < 0.2 else seed.storage_file.name)
            victim.write_bytes(mutate(victim.read_bytes(), r, text=victim.suffix == ".yaml"))
            return target

        print(f"fuzzing: {args.log} logs, {args.scenario} scenarios, {args.bag} bags "
              f"(seed {args.seed})", file=sys.stderr)  # fmt: skip
        tallies["log reader"] = run_target("log", args.log, log_input, _read_log, rng, args.out)
        tallies["scenario parser"] = run_target(
            "scenario", args.scenario, scenario_input, _read_scenario, rng, args.out
        )
        tallies["bag reader"] = run_target("bag", args.bag, bag_input, _read_bag, rng, args.out)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    total = sum(t.inputs for t in tallies.values())
    print(f"{'target':<16}{'inputs':>9}{'read':>9}{'refused':>9}{'failed':>8}{'>1 s':>6}"
          f"{'slowest':>10}")  # fmt: skip
    for name, t in tallies.items():
        print(f"{name:<16}{t.inputs:>9}{t.read:>9}{t.refused:>9}{t.failed:>8}{t.slow:>6}"
              f"{t.slowest_s:>9.3f}s  {t.errors or ''}")  # fmt: skip
    print(f"{total} inputs in {time.perf_counter() - started:.0f} s; peak memory "
          f"{peak / 1024:.0f} MiB ({(peak - baseline) / 1024:.0f} MiB over the start)")  # fmt: skip
    bad = any(t.failed or t.slow for t in tallies.values())
    return 1 if bad or (peak - baseline) / 1024 > 256 else 0


if __name__ == "__main__":
    raise SystemExit(main())
