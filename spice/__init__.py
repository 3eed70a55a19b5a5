"""SPICE: a platform for swarm production research.

Every component emits typed events (`spice.events`) to one append-only MCAP
log per run (`spice.log`); the live system is a set of deterministic reducers
over that stream, so runs can be replayed, re-planned and queried.

In a notebook, `spice.open("run.mcap")` and `spice.connect("runs.duckdb")` give a
run's events and a database's SQL as pandas DataFrames (`spice.notebook`,
docs/notebook.md). They are loaded on first use: `import spice` stays as light as
every `spice ...` command needs it.
"""

# Not `typing.TYPE_CHECKING`: `typing` alone costs more than the rest of `import spice`;
# type checkers take the name for what it means.
TYPE_CHECKING = False
if TYPE_CHECKING:
    from spice.notebook import Database, ReplayCheck, Run, connect, open

__version__ = "0.1.0"

#: The notebook API (`spice.notebook`), imported when one of these is first asked for.
_NOTEBOOK = ("Database", "ReplayCheck", "Run", "connect", "open")

__all__ = ["Database", "ReplayCheck", "Run", "__version__", "connect", "open"]


def __getattr__(name: str) -> object:
    if name in _NOTEBOOK:
        from spice import notebook

        return getattr(notebook, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted({*globals(), *_NOTEBOOK} - {"TYPE_CHECKING"})
