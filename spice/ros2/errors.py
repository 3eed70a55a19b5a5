"""Errors of reading and writing ROS 2 bags."""

from __future__ import annotations

from spice.errors import SpiceError

__all__ = ["BagError"]


class BagError(SpiceError):
    """A ROS 2 bag could not be read (or nothing in it could be imported)."""
