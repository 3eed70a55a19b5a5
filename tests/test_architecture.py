"""The architecture as checks: layers, no circles, small modules, strategies by registry.

The import contracts live in `pyproject.toml` (`[tool.importlinter]`) and are
checked by import-linter, here and in `python3 dev.py lint`; the rest are
read off the sources.
"""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

from spice.kernel.strategies import strategy_names

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "spice"
#: The modules where a strategy's name may be spelled: the registry and the strategies' own.
_STRATEGY_HOMES = ("kernel/strategies.py", "traffic/stap/", "traffic/fpsp/")
_MAX_LINES = 400


def _modules() -> list[Path]:
    return sorted(PACKAGE.rglob("*.py"))


def test_the_import_contracts_hold() -> None:
    """Layers (nothing imports upwards) and no import circles at any depth."""
    done = subprocess.run(
        [str(Path(sys.executable).with_name("lint-imports")), "--no-cache"],
        cwd=ROOT,
        capture_output=True,
        text=True,
    )
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-2000:]
    assert "2 kept, 0 broken" in done.stdout


def test_no_module_is_over_400_lines() -> None:
    long = {
        str(p.relative_to(ROOT)): n
        for p in _modules()
        if (n := len(p.read_text(encoding="utf-8").splitlines())) > _MAX_LINES
    }
    assert not long, f"modules over {_MAX_LINES} lines: {long}"


def _compared_names(tree: ast.AST, names: frozenset[str]) -> list[tuple[int, str]]:
    """Strategy names in comparisons, `in` tests, dict keys and `startswith` calls."""
    found = []
    for node in ast.walk(tree):
        constants: list[ast.expr] = []
        if isinstance(node, ast.Compare):
            constants = [node.left, *node.comparators]
            for side in list(constants):
                if isinstance(side, ast.Tuple | ast.List | ast.Set):
                    constants += side.elts
        elif isinstance(node, ast.Dict):
            constants = [k for k in node.keys if k is not None]
        elif (
            isinstance(node, ast.Call)
            and isinstance(node.func, ast.Attribute)
            and node.func.attr in ("startswith", "endswith")
        ):
            constants = list(node.args)
        for c in constants:
            if not (isinstance(c, ast.Constant) and isinstance(c.value, str)):
                continue
            # A prefix of a name counts too (`startswith("fpsp")`), when it is more than a letter.
            prefix = len(c.value) >= 3 and any(n.startswith(c.value) for n in names)
            if c.value in names or prefix:
                found.append((c.lineno, c.value))
    return found


def test_a_strategy_name_is_tested_only_in_the_registry_and_its_own_package() -> None:
    names = frozenset(strategy_names())
    assert {"stap", "fpsp-sq", "fpsp-dq"} <= names
    offenders = []
    for path in _modules():
        rel = path.relative_to(PACKAGE).as_posix()
        if rel.startswith(_STRATEGY_HOMES):
            continue
        for line, name in _compared_names(ast.parse(path.read_text(encoding="utf-8")), names):
            offenders.append(f"spice/{rel}:{line}: {name!r}")
    assert not offenders, "strategy names tested outside the registry:\n" + "\n".join(offenders)


@pytest.mark.parametrize(
    "source",
    [
        'if config.strategy == "stap": pass',
        'x = {"fpsp-dq": 1}',
        'ok = name.startswith("fpsp")',
        'ok = s in ("stap", "fpsp-sq")',
    ],
)
def test_the_name_check_sees_what_it_looks_for(source: str) -> None:
    assert _compared_names(ast.parse(source), frozenset(strategy_names()))


def test_nothing_points_outside_the_repository() -> None:
    """A clone has no `../shared`: what users need is in `docs/` (issue 17)."""
    root = Path(__file__).resolve().parents[1]
    tracked = subprocess.run(
        ["git", "ls-files", "README.md", "docs", "spice", "pipelines", "dev.py", "bench"],
        cwd=root, capture_output=True, text=True, check=True,
    ).stdout.split()  # fmt: skip
    pointing = [
        name
        for name in tracked
        if name.endswith((".md", ".py", ".toml"))
        and "../shared" in (root / name).read_text(encoding="utf-8")
    ]
    assert pointing == []
