#!/usr/bin/env python3
"""Set up the project's virtual environment and run one job in it.

    python3 dev.py demo   # the lab test, then a reduced campaign and its report
    python3 dev.py test   # the whole test suite
    python3 dev.py quick  # the tests but the whole-system ones, for the inner loop
    python3 dev.py lint   # ruff (lint and format), mypy and the import contracts
    python3 dev.py check  # lint, then the tests

Needs nothing but Python 3.11+. The environment lives in `.venv/` and is
reinstalled only when `pyproject.toml` changes (a hash of it is kept in the
venv), so the second call of any job starts at once.
"""

from __future__ import annotations

import hashlib
import os
import subprocess
import sys
import venv
from pathlib import Path

ROOT = Path(__file__).resolve().parent
VENV = ROOT / ".venv"
STAMP = VENV / "spice-installed.sha256"
BIN = VENV / ("Scripts" if os.name == "nt" else "bin")


def _project_hash() -> str:
    return hashlib.sha256((ROOT / "pyproject.toml").read_bytes()).hexdigest()


def ensure_venv() -> None:
    """Create `.venv` if needed and install the project with its dev extras."""
    if sys.version_info < (3, 11):  # noqa: UP036 - dev.py runs before any check
        sys.exit(f"error: SPICE needs Python 3.11 or newer, this is {sys.version.split()[0]}")
    if not (BIN / "python").exists():
        print(f"creating virtual environment in {VENV}", flush=True)
        venv.EnvBuilder(with_pip=True, clear=True).create(VENV)
    want = _project_hash()
    if STAMP.exists() and STAMP.read_text().strip() == want:
        return
    print("installing spice and its dependencies into .venv (once)", flush=True)
    pip = [str(BIN / "python"), "-m", "pip", "--disable-pip-version-check", "-q"]
    subprocess.run([*pip, "install", "--upgrade", "pip"], check=True)
    subprocess.run([*pip, "install", "-e", f"{ROOT}[dev]"], check=True)
    # FPSP's and the queue points' numba kernels compile once (about 12 s) and are cached:
    # here, rather than in the first run or in every test worker at once.
    print("compiling SPICE's numeric kernels (once)", flush=True)
    warm = "from spice.compiled import warm; print(f'compiled in {warm():.1f} s')"
    subprocess.run([str(BIN / "python"), "-c", warm], check=True, cwd=ROOT)
    STAMP.write_text(want)


def run(*argv: str) -> int:
    """Run a program from the venv with the repository as working directory."""
    return subprocess.run([str(BIN / argv[0]), *argv[1:]], cwd=ROOT).returncode


def demo() -> int:
    """Simulate the report's lab test (STAP, 5 carriers, 10 minutes), then its metrics and
    plot; then a reduced campaign (`pipelines/demo.toml`, 30 runs of 300 s) and its report."""
    log, png = "runs/stap-5.mcap", "runs/stap-5.png"
    args = ["--floor", "lab", "--strategy", "stap", "--carriers", "5", "--duration", "600"]
    return (
        run("spice", "run", *args, "--seed", "1", "-o", log, "--force")
        or run("spice", "metrics", log)
        or run("spice", "plot", log, "-o", png)
        or print(f"plot of the run: {png}")
        or run("spice", "campaign", "pipelines/demo.toml", "-o", "runs/demo")
        # The metrics window is the runs' 300 s after the last carrier is on, as the
        # report's 600 s are for its 10-minute runs.
        or run("spice", "report", "runs/demo", "-o", "reports/demo", "--last", "300")
        or print("report of the campaign: reports/demo/report.html")
        or 0
    )


def test() -> int:
    """Run the whole test suite, on every core (pytest-xdist): half the wall time on two."""
    return run("python", "-m", "pytest", "-n", "auto", *sys.argv[2:])


def quick() -> int:
    """The inner loop's tests: all but the whole-system modules (`slow`, tests/conftest.py)."""
    return run("python", "-m", "pytest", "-n", "auto", "-m", "not slow", *sys.argv[2:])


def lint() -> int:
    """Ruff's lint and format checks, mypy, and the layering (import-linter)."""
    code = ("spice", "tests", "bench", "dev.py")
    return (
        run("ruff", "check", *code)
        or run("ruff", "format", "--check", *code)
        or run("mypy")
        or run("lint-imports")
    )


def check() -> int:
    """Lint and type-check, then test."""
    return lint() or test()


JOBS = {"demo": demo, "test": test, "quick": quick, "lint": lint, "check": check}


def main() -> int:
    if len(sys.argv) < 2 or sys.argv[1] not in JOBS:
        print(f"usage: python3 dev.py {{{','.join(JOBS)}}} [args]", file=sys.stderr)
        return 2
    ensure_venv()
    return JOBS[sys.argv[1]]()


if __name__ == "__main__":
    sys.exit(main())
