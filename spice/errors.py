"""The error hierarchy: one root, one subclass per area.

Every message is a whole sentence naming the bad value and, where there is
one, the fix. The CLI prints a `SpiceError` as one line on stderr and exits
with code 2; anything else is a bug and keeps its traceback.
"""

from __future__ import annotations

__all__ = ["ConfigError", "LiveError", "LogError", "SpiceError", "UsageError"]


class SpiceError(Exception):
    """Root of every error SPICE reports to a user."""


class LogError(SpiceError):
    """An MCAP log could not be written or read."""


class ConfigError(SpiceError):
    """A scenario, campaign or other configuration file is invalid."""


class UsageError(SpiceError):
    """A command was called with arguments that cannot work together."""


class LiveError(SpiceError):
    """A live view could not be served (the port is taken, the host cannot be bound)."""
