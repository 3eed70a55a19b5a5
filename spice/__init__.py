"""SPICE: a platform for swarm production research.

Every component emits typed events (`spice.events`) to one append-only MCAP
log per run (`spice.log`); the live system is a set of deterministic reducers
over that stream, so runs can be replayed, re-planned and queried.
"""

__version__ = "0.1.0"

__all__ = ["__version__"]
