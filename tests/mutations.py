"""Seeded byte and text mutations of valid inputs, for fuzzing readers and parsers.

`bench/fuzz.py` runs a campaign of them; tests replay a few hundred with a fixed
seed. Each mutation is drawn from the given `random.Random`, so a seed names an
input exactly.
"""

from __future__ import annotations

import random
import re

__all__ = ["mutate"]

_INTERESTING = (0, 1, 0x7F, 0x80, 0xFF, 0x7FFF_FFFF, 0xFFFF_FFFF, 1 << 40, (1 << 63) - 1)
_NUMBERS = re.compile(rb"-?\d+(\.\d+)?([eE][-+]?\d+)?")
_SPECIAL = (b"nan", b"inf", b"-inf", b"1e300", b"-1", b"0", b"1e-300", b'"x"', b"[]", b"{}")


def mutate(data: bytes, rng: random.Random, text: bool = False) -> bytes:
    """`data` with 1 to 6 random mutations."""
    out = bytearray(data)
    for _ in range(rng.randint(1, 6)):
        kind = rng.randrange(9 if text else 7)
        n = len(out)
        if n == 0:
            out += bytes([rng.randrange(256)])
            continue
        at = rng.randrange(n)
        if kind == 0:
            out[at] ^= 1 << rng.randrange(8)
        elif kind == 1:
            out[at] = rng.choice((0, 0xFF, 0x7F, 0x80, rng.randrange(256)))
        elif kind == 2:
            width = rng.choice((4, 8))
            value = rng.choice(_INTERESTING) & ((1 << (8 * width)) - 1)
            out[at : at + width] = value.to_bytes(width, "little")
        elif kind == 3:
            out[at:at] = bytes(rng.randrange(256) for _ in range(rng.randint(1, 16)))
        elif kind == 4:
            del out[at : at + rng.randint(1, 64)]
        elif kind == 5:
            piece = out[at : at + rng.randint(1, 256)]
            where = rng.randrange(len(out))
            out[where:where] = piece
        elif kind == 6:
            del out[rng.randrange(n) :]
        elif kind == 7:  # a number swapped for a special value
            found = list(_NUMBERS.finditer(bytes(out)))
            if found:
                m = rng.choice(found)
                out[m.start() : m.end()] = rng.choice(_SPECIAL)
        else:  # a line dropped or repeated
            lines = bytes(out).split(b"\n")
            i = rng.randrange(len(lines))
            if rng.random() < 0.5:
                del lines[i]
            else:
                lines.insert(i, lines[i])
            out = bytearray(b"\n".join(lines))
    return bytes(out)
