"""Seekable noise: a draw depends on (seed, stream, tick) only, never on history or process."""

from __future__ import annotations

import math
import os
import random
import subprocess
import sys
import zlib

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from spice.sim import NoiseSource, SimError, stream_id

SIGMA = (0.02, 0.01)


def fresh(tick: int, seed: int = 7, stream: int | tuple[int, ...] = 3) -> tuple[float, ...]:
    """The draw of a brand-new source: nothing cached, nothing replayed."""
    return NoiseSource(seed, stream, SIGMA).draw(tick)


def test_draws_do_not_depend_on_order_or_cache() -> None:
    ticks = list(range(3000))
    forward = NoiseSource(7, 3, SIGMA)
    in_order = [forward.draw(t) for t in ticks]
    shuffled = ticks[:]
    random.Random(1).shuffle(shuffled)
    jumping = NoiseSource(7, 3, SIGMA)
    out_of_order = {t: jumping.draw(t) for t in shuffled}
    assert [out_of_order[t] for t in ticks] == in_order
    assert [fresh(t) for t in (0, 1023, 1024, 2047, 2048, 2999)] == [
        in_order[t] for t in (0, 1023, 1024, 2047, 2048, 2999)
    ]


@settings(max_examples=50)
@given(st.lists(st.integers(0, 10_000), min_size=1, max_size=40), st.integers(1, 64))
def test_any_draw_sequence_matches_fresh_sources(ticks: list[int], block: int) -> None:
    source = NoiseSource(11, (5, 2), SIGMA, block=block)
    for t in ticks:
        assert source.draw(t) == NoiseSource(11, (5, 2), SIGMA, block=block).draw(t)


def test_a_fork_at_any_tick_draws_what_the_original_drew() -> None:
    original = NoiseSource(42, 0, SIGMA, block=100)
    history = [original.draw(t) for t in range(1000)]
    fork = NoiseSource(42, 0, SIGMA, block=100)
    assert [fork.draw(t) for t in range(537, 1000)] == history[537:]


def test_seeds_streams_and_ticks_give_different_values() -> None:
    base = [fresh(t) for t in range(50)]
    assert len(set(base)) == 50
    assert base != [fresh(t, seed=8) for t in range(50)]
    assert base != [fresh(t, stream=4) for t in range(50)]
    assert base != [fresh(t, stream=(3, 0)) for t in range(50)]
    assert [fresh(t, stream=(3,)) for t in range(50)] == base


def test_values_are_normal_with_the_given_sigma() -> None:
    source = NoiseSource(2023, stream_id("test.stats"), (0.5, 2.0, 0.0), block=1000)
    draws = np.array([source.draw(t) for t in range(20_000)])
    n = len(draws)
    assert np.all(draws[:, 2] == 0.0)
    for k, sigma in enumerate((0.5, 2.0)):
        assert abs(draws[:, k].mean()) < 4 * sigma / math.sqrt(n)
        assert draws[:, k].std() == pytest.approx(sigma, rel=0.03)
        # About 68.3 % within one sigma, as a normal distribution has.
        assert np.mean(np.abs(draws[:, k]) < sigma) == pytest.approx(0.6827, abs=0.015)
    assert abs(np.corrcoef(draws[:, 0], draws[:, 1])[0, 1]) < 4 / math.sqrt(n)
    lagged = np.corrcoef(draws[:-1, 0], draws[1:, 0])[0, 1]
    assert abs(lagged) < 4 / math.sqrt(n)


def test_stream_id_is_crc32_of_the_utf8_name() -> None:
    assert stream_id("sim.slip") == zlib.crc32(b"sim.slip")
    assert stream_id("größe") == zlib.crc32("größe".encode())
    assert stream_id("a") != stream_id("b")


def test_draws_and_stream_ids_are_the_same_in_other_processes() -> None:
    code = (
        "from spice.sim import NoiseSource, stream_id;"
        "s = stream_id('sim.slip');"
        "print(s, NoiseSource(99, (s, 4), (0.02, 0.01)).draw(5000))"
    )
    here = stream_id("sim.slip")
    expected = f"{here} {NoiseSource(99, (here, 4), (0.02, 0.01)).draw(5000)}"
    for hash_seed in ("0", "1", "12345"):
        env = {**os.environ, "PYTHONHASHSEED": hash_seed}
        out = subprocess.run(
            [sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True
        )
        assert out.stdout.strip() == expected


def test_only_two_blocks_are_kept() -> None:
    source = NoiseSource(1, 1, SIGMA, block=10)
    for t in range(0, 100, 5):
        source.draw(t)
    assert len(source._blocks) == 2


def test_bad_arguments_raise_sim_error() -> None:
    with pytest.raises(SimError, match="tick"):
        NoiseSource(1, 1, SIGMA).draw(-1)
    with pytest.raises(SimError, match="seed"):
        NoiseSource(-1, 1, SIGMA)
    with pytest.raises(SimError, match="stream"):
        NoiseSource(1, (2, -3), SIGMA)
    for sigma in ((), (-0.1,), (math.nan,)):
        with pytest.raises(SimError, match="sigma"):
            NoiseSource(1, 1, sigma)
    with pytest.raises(SimError, match="block"):
        NoiseSource(1, 1, SIGMA, block=0)
