"""The campaign's own error: a run that failed, or an executor that cannot be used."""

from __future__ import annotations

from spice.errors import SpiceError

__all__ = ["CampaignError"]


class CampaignError(SpiceError):
    """A campaign could not go on: a run failed (the message names it) or the cluster asked
    for cannot be reached or cannot see the output folder."""
