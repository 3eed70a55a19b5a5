"""`import spice` stays light and lists the notebook API; the API loads on first use."""

from __future__ import annotations

import subprocess
import sys

import pytest

import spice

API = ("Database", "ReplayCheck", "Run", "connect", "open")


def _python(code: str) -> str:
    done = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=120
    )
    return done.stdout.strip()


def test_import_spice_loads_neither_the_api_nor_pandas() -> None:
    out = _python(
        "import sys, spice; "
        "print(sorted(m for m in ('spice.notebook', 'pandas', 'duckdb', 'msgspec') "
        "if m in sys.modules))"
    )
    assert out == "[]"


def test_the_first_use_of_a_name_loads_the_api() -> None:
    out = _python(
        "import sys, spice; spice.open; print('spice.notebook' in sys.modules, 'duckdb' in "
        "sys.modules)"
    )
    assert out == "True False"  # DuckDB waits for spice.connect


def test_dir_lists_the_public_names_and_the_version() -> None:
    names = dir(spice)
    for name in (*API, "__version__"):
        assert name in names
    assert spice.__version__ == "0.1.0"
    assert set(spice.__all__) == {*API, "__version__"}


def test_every_name_is_the_notebook_module_s() -> None:
    from spice import notebook

    for name in API:
        assert getattr(spice, name) is getattr(notebook, name)


def test_an_unknown_name_is_an_attribute_error() -> None:
    with pytest.raises(AttributeError, match="has no attribute 'nope'"):
        spice.nope  # noqa: B018
