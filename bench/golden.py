"""Golden outputs: run a fixed set of commands and hash everything they write.

A change of structure (a refactor, a faster path) must leave every log byte for
byte as it was. This script runs the same commands against a checkout, through
the command line only (so it runs unchanged on old and new code), and writes a
manifest of SHA-256 digests, one per output:

    .venv/bin/python bench/golden.py OUT                # this checkout
    .venv/bin/python bench/golden.py OUT --root WORKTREE  # another checkout's code
    .venv/bin/python bench/golden.py --compare A/golden.json B/golden.json
    .venv/bin/python bench/golden.py --compare bench/golden.json OUT/golden.json

`bench/golden.json` is the set as last recorded on purpose (its `_environment`
names the versions; the digests hold for those): a change that means to alter
runs records it anew and says in its commit what changed and why.

Runs start at one fixed instant (`SOURCE_DATE_EPOCH`), so their clock origin and
log times are the same in every checkout. Logs are hashed as whole files with their
wall-clock values (`created_at`, `wall_s`, fixed width) blanked: everything else in
them, chunking, indexes, schemas, CRCs, must match. Bags are hashed file by file; printed outputs as
text, with the timings they print removed. A bag's times are the run clock
plus the log's `created_at`, so `--reference A` exports A's copy of the log
(made by the other checkout) instead of this run's. Outputs name absolute
paths (the floor map, an imported bag): run both checkouts at the same paths
(`unshare --mount` with a bind mount of the other `spice/` does it).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import re
import shutil
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

_WALL = [
    # MCAP strings are a 4-byte little-endian length and the bytes.
    re.compile(rb"(created_at\x19\x00\x00\x00)[0-9T:+-]{25}"),
    re.compile(rb"(wall_s\x0c\x00\x00\x00)[0-9.]{12}"),
]
_TIMING = re.compile(r"\d+(\.\d+)? s\b")

_FAULTS = """
[[faults]]
carrier = "polybot02"
at_s = 30.0
kind = "disconnect"
for_s = 8.0

[[faults]]
carrier = "polybot03"
at_s = 60.05
kind = "disconnect"

[[faults]]
carrier = "polybot03"
at_s = 75.0
kind = "reconnect"
"""


def log_digest(path: Path) -> str:
    """SHA-256 of a log with its wall-clock values blanked."""
    data = path.read_bytes()
    for pattern in _WALL:
        data = pattern.sub(lambda m: m.group(1) + b"0" * (m.end() - m.end(1)), data)
    return hashlib.sha256(data).hexdigest()


def tree_digest(folder: Path) -> str:
    """SHA-256 over a folder's files (names and bytes), sorted by name."""
    digest = hashlib.sha256()
    for path in sorted(p for p in folder.rglob("*") if p.is_file()):
        digest.update(path.relative_to(folder).as_posix().encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()


def text_digest(text: str) -> str:
    """SHA-256 of printed output without its timings."""
    return hashlib.sha256(_TIMING.sub("<t>", text).encode()).hexdigest()


class Golden:
    """Runs `python -m spice` in `out` with `root` first on the path."""

    def __init__(
        self, out: Path, root: Path | None, python: str, reference: Path | None = None
    ) -> None:
        self.out, self.python, self.reference = out, python, reference
        # Every run starts at one instant (`spice.log.clock`): log times are epoch times, and
        # the same instant makes two checkouts' logs comparable byte for byte.
        self.env = dict(os.environ, SPICE_CACHE_DIR="", SOURCE_DATE_EPOCH="1798000000")
        if root is not None:
            self.env["PYTHONPATH"] = str(root)
        self.digests: dict[str, str] = {}

    def spice(self, *args: str) -> str:
        done = subprocess.run(
            [self.python, "-m", "spice", *args],
            cwd=self.out,
            env=self.env,
            capture_output=True,
            text=True,
        )
        if done.returncode != 0:
            raise SystemExit(f"spice {' '.join(args)} failed:\n{done.stderr}")
        return done.stdout

    def case(self, name: str, make: Callable[[], str]) -> None:
        started = time.perf_counter()
        self.digests[name] = make()
        print(f"{name:58s} {self.digests[name][:16]}  {time.perf_counter() - started:5.1f} s")

    def run(self, name: str, *args: str) -> str:
        log = f"{name}.mcap"
        self.case(name, lambda: self._run(log, args))
        return log

    def _run(self, log: str, args: tuple[str, ...]) -> str:
        self.spice("run", *args, "-o", log, "--force")
        return log_digest(self.out / log)


def cases(g: Golden) -> None:
    """Every output the golden set covers."""
    logs: dict[str, str] = {}
    for strategy in ("stap", "fpsp-sq", "fpsp-dq"):
        for carriers in (1, 5, 12):
            for seed in (1, 2):
                name = f"run-{strategy}-{carriers}-s{seed}"
                logs[name] = g.run(
                    name,
                    *("--strategy", strategy, "--carriers", str(carriers)),
                    *("--seed", str(seed), "--duration", "600"),
                )
    g.run("run-stap-50", "--carriers", "50", "--duration", "300")
    g.run("run-fpsp-dq-20", "--strategy", "fpsp-dq", "--carriers", "20", "--duration", "300")
    g.run("run-fpsp-sq-promote", "--strategy", "fpsp-sq", "--priority", "promote-on-fail")
    g.run("run-fpsp-dq-shortest", "--strategy", "fpsp-dq", "--priority", "shortest-remaining")
    g.run("run-stap-shortest-wait", "--allocator", "shortest-wait", "--seed", "3")
    g.run("run-fpsp-sq-shortest-wait", "--strategy", "fpsp-sq", "--allocator", "shortest-wait")
    lab = g.out / "lab_faults.toml"
    _faults_scenario(g, lab)
    g.run("run-faults-stap", "--scenario", str(lab), "--duration", "200")
    g.run("run-faults-fpsp-sq", "--scenario", str(lab), "--strategy", "fpsp-sq")

    base = logs["run-stap-5-s1"]
    for name, args in {
        "replan-stap-to-fpsp-dq": ("--strategy", "fpsp-dq"),
        "replan-stap-to-fpsp-sq-at-300": ("--strategy", "fpsp-sq", "--from", "300"),
        "replan-stap-allocator-at-120": ("--allocator", "shortest-wait", "--from", "120"),
    }.items():
        g.case(name, lambda n=name, a=args: _replan(g, base, n, a))  # type: ignore[misc]
    fork = logs["run-fpsp-sq-5-s2"]
    # (A fork from FPSP to STAP is refused: FPSP's poses are off STAP's cells, issue 20.)
    g.case(
        "replan-fpsp-sq-to-fpsp-dq-at-200",
        lambda: _replan(g, fork, "rp2", ("--strategy", "fpsp-dq", "--from", "200")),
    )
    g.case("replay-all-fork", lambda: text_digest(g.spice("replay", "rp2.mcap", "--scope", "all")))

    for name in ("run-stap-5-s1", "run-fpsp-dq-5-s1", "run-fpsp-sq-12-s2"):
        log = logs[name]
        g.case(f"metrics-{name}", lambda lg=log: text_digest(g.spice("metrics", lg, "--json")))
        g.case(
            f"state-{name}-at-333",
            lambda lg=log: text_digest(g.spice("state", lg, "--at", "333.3", "--json")),
        )
        g.case(
            f"replay-control-{name}",
            lambda lg=log: text_digest(g.spice("replay", lg, "--scope", "control", "-j", "1")),
        )
        g.case(
            f"replay-control-j2-{name}",
            lambda lg=log: text_digest(g.spice("replay", lg, "--scope", "control", "-j", "2")),
        )
        g.case(f"replay-all-{name}", lambda lg=log: text_digest(g.spice("replay", lg)))
        g.case(
            f"events-{name}",
            lambda lg=log: text_digest(g.spice("events", lg, "--since", "100", "--until", "110")),
        )
    g.case("diff", lambda: text_digest(g.spice("diff", logs["run-stap-5-s1"], "rp2.mcap")))

    g.case("export-bag", lambda: _export(g, logs["run-fpsp-dq-5-s1"], "bag"))
    g.case("import-exported", lambda: _import(g, "bag", "imported.mcap", ()))
    g.case(
        "import-exported-last-120",
        lambda: _import(g, "bag", "imported-120.mcap", ("--last", "120")),
    )
    g.case("real-bag", lambda: _real_bag(g))
    g.case("import-real", lambda: _import(g, "real", "real.mcap", ()))
    g.case(
        "import-real-last-60",
        lambda: _import(
            g, "real", "real-60.mcap", ("--last", "60", "--robots", "polybot03,polybot04")
        ),
    )
    g.case(
        "replan-real-fpsp-sq",
        lambda: _replan(g, "real.mcap", "real-fpsp-sq", ("--strategy", "fpsp-sq")),
    )
    g.case(
        "metrics-real",
        lambda: text_digest(g.spice("metrics", "real.mcap", "--json", "--last", "0")),
    )

    campaign = g.out / "mini.toml"
    campaign.write_text(
        'name = "mini"\nscenario = "lab"\nduration_s = 120\nrepetitions = 2\nbase_seed = 7\n\n'
        '[factors]\nstrategy = ["stap", "fpsp-sq"]\ncarriers = [3]\n',
        encoding="utf-8",
    )
    g.case("campaign", lambda: _campaign(g))
    g.case("report-json", lambda: _report(g))


def _faults_scenario(g: Golden, path: Path) -> None:
    """The shipped lab with three faults, its floor path made absolute."""
    code = "from spice.scenario import load_scenario; print(load_scenario('lab').source)"
    lab = Path(
        subprocess.run(
            [g.python, "-c", code], env=g.env, capture_output=True, text=True, check=True
        ).stdout.strip()
    )
    text = lab.read_text(encoding="utf-8")
    floor = (lab.parent / "../maps/a4_lab.yaml").resolve()
    text = text.replace('floor = "../maps/a4_lab.yaml"', f'floor = "{floor.as_posix()}"')
    path.write_text(text + "\n" + _FAULTS, encoding="utf-8")


def _replan(g: Golden, log: str, name: str, args: tuple[str, ...]) -> str:
    g.spice("replan", log, *args, "-o", f"{name}.mcap", "--force")
    return log_digest(g.out / f"{name}.mcap")


def _export(g: Golden, log: str, bag: str) -> str:
    if g.reference is not None:  # the same bytes, wall clock included, on both sides
        shutil.copyfile(g.reference / log, g.out / log)
    g.spice("export", log, "--rosbag2", bag, "--force")
    return tree_digest(g.out / bag)


def _import(g: Golden, bag: str, log: str, args: tuple[str, ...]) -> str:
    out = g.spice("import", bag, "-o", log, "--force", *args)
    return log_digest(g.out / log) + ":" + text_digest(out)


def _real_bag(g: Golden) -> str:
    """A scripted Humble recording of six carriers (the tests' fixture bag)."""
    code = (
        "import sys, shutil\n"
        "try:\n from tests.ros2.bags import write_bag\n"
        # a checkout from before the bag writer moved out of the package into tests/
        "except ImportError:\n from spice.ros2.fixtures import write_bag\n"
        "shutil.rmtree('real', ignore_errors=True)\n"
        "write_bag('real', carriers=6, duration_s=240.0)\n"
    )
    env = dict(g.env)
    # The tests' bag writer: from the checkout the script runs in (or the one it runs from).
    here = (str(Path(__file__).resolve().parents[1]), os.getcwd())
    env["PYTHONPATH"] = os.pathsep.join(p for p in (g.env.get("PYTHONPATH"), *here) if p)
    subprocess.run([g.python, "-c", code], cwd=g.out, env=env, check=True)
    return tree_digest(g.out / "real")


def _campaign(g: Golden) -> str:
    g.spice("campaign", "mini.toml", "-o", "camp", "--jobs", "2")
    logs = sorted((g.out / "camp").rglob("*.mcap"))
    return hashlib.sha256("".join(f"{p.name}:{log_digest(p)}" for p in logs).encode()).hexdigest()


def _report(g: Golden) -> str:
    g.spice("report", "camp", "-o", "rep", "--last", "60")
    return hashlib.sha256((g.out / "rep" / "report.json").read_bytes()).hexdigest()


def environment(python: str, env: dict[str, str]) -> dict[str, str]:
    """The versions the digests depend on (numpy's normal sampler, zstd's output, ...)."""
    code = (
        "import json, platform, importlib.metadata as m\n"
        "names = ['numpy', 'msgspec', 'mcap', 'zstandard', 'scipy', 'rosbags', 'duckdb']\n"
        "print(json.dumps({'python': platform.python_version(), "
        "**{n: m.version(n) for n in names}}))"
    )
    done = subprocess.run([python, "-c", code], env=env, capture_output=True, text=True)
    return dict(json.loads(done.stdout)) if done.returncode == 0 else {}


def compare(a: Path, b: Path) -> int:
    """Print the cases whose digests differ; 1 if any does."""
    left, right = json.loads(a.read_text()), json.loads(b.read_text())
    if left.pop("_environment", None) != right.pop("_environment", None):
        print("note: the two were made with other versions of the libraries (_environment)")
    differ = [k for k in sorted(set(left) | set(right)) if left.get(k) != right.get(k)]
    for key in differ:
        print(
            f"differs: {key}: {left.get(key, 'missing')[:16]} != {right.get(key, 'missing')[:16]}"
        )
    same = len(set(left) & set(right)) - len([k for k in differ if k in left and k in right])
    print(f"{same} of {len(set(left) | set(right))} outputs identical")
    return 1 if differ else 0


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("out", nargs="?", type=Path, help="folder for the outputs")
    parser.add_argument(
        "--root", type=Path, help="the checkout whose code runs (default: installed)"
    )
    parser.add_argument("--python", default=sys.executable)
    parser.add_argument("--compare", nargs=2, type=Path, metavar=("A", "B"))
    parser.add_argument("--reference", type=Path, help="export the other checkout's log")
    args = parser.parse_args()
    if args.compare:
        return compare(*args.compare)
    if args.out is None:
        parser.error("give OUT, or --compare A B")
    args.out.mkdir(parents=True, exist_ok=True)
    reference = args.reference and args.reference.resolve()
    g = Golden(args.out.resolve(), args.root and args.root.resolve(), args.python, reference)
    cases(g)
    # Logs name the floor map's and an imported bag's absolute paths: the digests hold for
    # the same checkout folder and output folder too.
    where = {"checkout": str(Path(__file__).resolve().parents[1]), "out": str(g.out)}
    digests = {"_environment": environment(g.python, g.env) | where, **g.digests}
    (args.out / "golden.json").write_text(json.dumps(digests, indent=1, sort_keys=True) + "\n")
    print(f"{len(g.digests)} digests in {args.out / 'golden.json'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
