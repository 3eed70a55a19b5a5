"""Counter-based, seekable gaussian noise for the simulator (DESIGN.md: randomness is an input).

A draw is a pure function of (seed, stream, tick): the ticks are cut into
blocks of `block` ticks, and block b of a stream comes from its own generator,
PCG64 seeded with `SeedSequence(entropy=seed, spawn_key=(*stream, b))`. That
is how `SeedSequence.spawn` derives independent children, so blocks and
streams are statistically independent, and any tick can be drawn without
replaying the ticks before it: a run forked at tick 30,000 draws exactly what
the original run drew from there on.

The values depend on the seed, the stream and the tick only: not on the order
of draws, the process, PYTHONHASHSEED (names become streams through CRC-32,
never `hash()`) or the block cache. They do depend on numpy's normal sampler,
which numpy keeps stable within a release series but may improve between
feature releases (NEP 19); the seed, stream and numpy version together
reproduce a run.

Uses in the simulator: actuation slip per carrier (`step`'s `slip`), e.g.
`NoiseSource(seed, (stream_id("sim.slip"), carrier_index), (0.02, 0.01))`.
"""

from __future__ import annotations

import math
import zlib

import numpy as np

from spice.sim.errors import SimError

__all__ = ["NoiseSource", "stream_id"]

# Two blocks: a run moves forward through the ticks, and a draw just behind a
# block boundary (a fork, a look-back of one tick) must not regenerate a block.
_CACHED_BLOCKS = 2


def stream_id(name: str) -> int:
    """A stable stream number for a component name: CRC-32 of its UTF-8 bytes.

    The same in every process and Python version, unlike `hash(name)`.
    """
    return zlib.crc32(name.encode("utf-8"))


class NoiseSource:
    """Gaussian noise, N(0, sigma[k]) in component k, indexed by tick.

    `draw(tick)` is a pure function of (seed, stream, tick, sigma); the object
    only caches the last two blocks it generated, so it is cheap to keep one
    per carrier. `block` sets the cache granularity and is part of the key:
    the same seed, stream and tick give other values with another block size.
    The cache makes an instance unsafe to share between threads, not impure.
    """

    __slots__ = ("_block", "_blocks", "_key", "_seed", "sigma")

    def __init__(
        self,
        seed: int,
        stream: int | tuple[int, ...],
        sigma: tuple[float, ...],
        block: int = 1024,
    ) -> None:
        key = (stream,) if isinstance(stream, int) else tuple(stream)
        if seed < 0 or any(k < 0 for k in key):
            raise SimError(
                f"The noise seed and stream must be non-negative integers, "
                f"not seed={seed!r}, stream={stream!r}."
            )
        if not sigma or any(not (math.isfinite(s) and s >= 0) for s in sigma):
            raise SimError(
                f"sigma must be a non-empty tuple of finite non-negative numbers, not {sigma!r}."
            )
        if block < 1:
            raise SimError(f"The noise block must be at least 1 tick long, not {block!r}.")
        self._seed = int(seed)
        self._key = tuple(int(k) for k in key)
        self.sigma = tuple(float(s) for s in sigma)
        self._block = int(block)
        self._blocks: dict[int, list[tuple[float, ...]]] = {}

    def __repr__(self) -> str:
        return (
            f"NoiseSource(seed={self._seed}, stream={self._key}, "
            f"sigma={self.sigma}, block={self._block})"
        )

    def forget(self) -> None:
        """Drop the cached blocks; a draw generates its block again, the same."""
        self._blocks = {}

    def __getstate__(self) -> tuple[int, tuple[int, ...], tuple[float, ...], int]:
        # The cache is not state: a copy draws the same values without it.
        return (self._seed, self._key, self.sigma, self._block)

    def __setstate__(self, state: tuple[int, tuple[int, ...], tuple[float, ...], int]) -> None:
        self._seed, self._key, self.sigma, self._block = state
        self._blocks = {}

    def uniform(self, tick: int) -> tuple[float, ...]:
        """The noise of `tick` mapped to (0, 1) through the normal CDF, one per entry of sigma.

        Uniform on (0, 1) for each entry whose sigma is non-zero (a zero sigma gives 0.5).
        """
        return tuple(
            0.5 * (1.0 + math.erf(d / (s * math.sqrt(2.0)))) if s else 0.5
            for d, s in zip(self.draw(tick), self.sigma, strict=True)
        )

    def draw(self, tick: int) -> tuple[float, ...]:
        """The noise of `tick` (>= 0): one value per entry of sigma."""
        index, offset = divmod(tick, self._block)
        rows = self._blocks.get(index)
        if rows is None:
            if tick < 0:
                raise SimError(f"Noise is drawn for ticks >= 0, not tick {tick!r}.")
            rows = self._generate(index)
        return rows[offset]

    def _generate(self, index: int) -> list[tuple[float, ...]]:
        seq = np.random.SeedSequence(entropy=self._seed, spawn_key=(*self._key, index))
        rng = np.random.Generator(np.random.PCG64(seq))
        values = rng.standard_normal((self._block, len(self.sigma))) * np.asarray(self.sigma)
        # Tuples of Python floats: indexing them per tick is several times cheaper than numpy rows.
        rows = [tuple(row) for row in values.tolist()]
        if len(self._blocks) >= _CACHED_BLOCKS:
            del self._blocks[next(iter(self._blocks))]  # the oldest: dicts keep insertion order
        self._blocks[index] = rows
        return rows
