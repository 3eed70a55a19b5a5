"""Errors of the simulator's building blocks.

`SimError` is the area's subclass of `SpiceError`; it also derives from
`ValueError` because every case is a bad argument (a negative time step, a
limit that is not positive, a tick before the start of the run).
"""

from __future__ import annotations

from spice.errors import SpiceError

__all__ = ["SimError"]


class SimError(SpiceError, ValueError):
    """A simulator kernel was given a parameter or argument that cannot work."""
