"""Every exception bad bytes can raise in the parsers becomes a `LogError` with the offset."""

from __future__ import annotations

import functools
import inspect
import struct
from collections.abc import Callable
from typing import Any, TypeVar

import zstandard
from mcap.exceptions import McapError

from spice.errors import LogError

__all__ = ["BAD_BYTES", "guarded"]

#: What bad bytes make the parsers below raise (not TypeError or
#: AttributeError: those are bugs here and keep their traceback).
BAD_BYTES = (
    struct.error,
    ValueError,
    KeyError,
    IndexError,
    OverflowError,
    EOFError,
    McapError,
    zstandard.ZstdError,
    RuntimeError,
)

_F = TypeVar("_F", bound=Callable[..., Any])


def guarded(method: _F) -> _F:
    """Turn what a malformed file raises inside `method` into a `LogError` with the offset."""

    def fail(self: Any, err: Exception) -> LogError:
        return LogError(f"{self._where(self._at)}: malformed data: {err}")

    if inspect.isgeneratorfunction(method):

        @functools.wraps(method)
        def generator(self: Any, *args: Any, **kwargs: Any) -> Any:
            try:
                yield from method(self, *args, **kwargs)
            except LogError:
                raise
            except BAD_BYTES as err:
                raise fail(self, err) from err

        return generator  # type: ignore[return-value]

    @functools.wraps(method)
    def function(self: Any, *args: Any, **kwargs: Any) -> Any:
        try:
            return method(self, *args, **kwargs)
        except LogError:
            raise
        except BAD_BYTES as err:
            raise fail(self, err) from err

    return function  # type: ignore[return-value]
