"""Progress of long work on stderr: a live bar on a terminal, plain lines anywhere else.

tqdm redraws its bar with carriage returns, which in a log file or a CI
transcript is one long line of noise. `progress(...)` gives tqdm's bar when
stderr is a terminal, and otherwise `Lines`: one line each time the work
passes another tenth of its total (`campaign: 45/90 run (50%)`), and one at
the end, so a redirected run still says how far it got. Work done within
`QUIET_S` of its start prints nothing there: a one-second ingest needs no
progress lines. (The wall clock decides only what is shown, never a result.)
"""

from __future__ import annotations

import sys
import time
from collections.abc import Iterable, Iterator
from typing import Any, TextIO, TypeVar

from tqdm import tqdm

__all__ = ["QUIET_S", "Lines", "progress"]

#: Seconds of work before `Lines` prints anything.
QUIET_S = 1.0

_T = TypeVar("_T")


def progress(
    iterable: Iterable[_T] | None = None,
    *,
    total: int | None = None,
    desc: str = "",
    unit: str = "it",
    disable: bool = False,
    initial: int = 0,
    file: TextIO | None = None,
    **bar: Any,
) -> Any:
    """A progress bar over `iterable` (or updated by hand) to `file` (stderr): tqdm's on a
    terminal, `Lines` elsewhere; nothing when `disable`."""
    out = sys.stderr if file is None else file
    if iterable is not None and total is None and hasattr(iterable, "__len__"):
        total = len(iterable)  # type: ignore[arg-type]
    if disable or not _is_terminal(out):
        return Lines(iterable, total=total, desc=desc, unit=unit, initial=initial, file=out,
                     disable=disable)  # fmt: skip
    return tqdm(iterable, total=total, desc=desc, unit=unit, initial=initial, file=out, **bar)


def _is_terminal(stream: TextIO) -> bool:
    try:
        return stream.isatty()
    except (AttributeError, ValueError):
        return False


class Lines:
    """tqdm's interface as plain lines: `update`, `set_postfix_str`, iteration, a context."""

    def __init__(
        self,
        iterable: Iterable[Any] | None,
        *,
        total: int | None,
        desc: str,
        unit: str,
        initial: int,
        file: TextIO,
        disable: bool,
    ) -> None:
        self.iterable = iterable
        self.total = total
        self.desc = desc
        self.unit = unit
        self.n = initial
        self.file = file
        self.disable = disable
        self.postfix = ""
        self._tenth = self._tenths()
        self._closed = False
        self._started = time.monotonic()

    def _tenths(self) -> int:
        return 0 if not self.total else (10 * self.n) // self.total

    def update(self, n: int = 1) -> None:
        """Count `n` more done; a line when another tenth of the total is passed."""
        self.n += n
        tenth = self._tenths()
        if tenth > self._tenth:
            self._tenth = tenth
            self._line()

    def set_postfix_str(self, text: str, refresh: bool = True) -> None:
        """Text for the next line's end (a loss, a rate)."""
        self.postfix = text

    def _line(self) -> None:
        if self.disable or time.monotonic() - self._started < QUIET_S:
            return
        of = f"/{self.total}" if self.total else ""
        pct = f" ({100 * self.n // self.total}%)" if self.total else ""
        tail = f", {self.postfix}" if self.postfix else ""
        print(f"{self.desc}: {self.n}{of} {self.unit}{pct}{tail}", file=self.file, flush=True)

    def close(self) -> None:
        """A last line, unless the last tenth already said it all."""
        if self._closed:
            return
        self._closed = True
        said_all = bool(self.total) and self.n == self.total and self._tenth >= 10
        if self.n and not said_all:
            self._line()

    def __iter__(self) -> Iterator[Any]:
        assert self.iterable is not None
        for item in self.iterable:
            yield item
            self.update()
        self.close()

    def __enter__(self) -> Lines:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
