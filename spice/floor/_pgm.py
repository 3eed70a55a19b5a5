"""Read a greyscale PGM image (Netpbm P5 binary or P2 ASCII) into a numpy array.

Parsed by hand, as the format is a short text header and a raster: a PIL
dependency would buy nothing here. Only 8-bit images (maxval 255) are read,
which is what ROS `map_saver` writes.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import numpy.typing as npt

from spice.errors import ConfigError

__all__ = ["read_pgm"]

_WHITESPACE = b" \t\r\n\v\f"


def read_pgm(path: Path) -> npt.NDArray[np.uint8]:
    """The pixels of the PGM at `path`, shape (height, width), row 0 the image's top.

    Raises ConfigError naming the file and what was wrong: not a file, not
    P5/P2, a header that is cut short or not numeric, maxval other than 255,
    or a raster with more or fewer pixels than the header promises.
    """
    try:
        blob = path.read_bytes()
    except OSError as err:
        raise ConfigError(f"{path}: cannot read the map image ({err.strerror}).") from err
    tokens, end = _header(path, blob)
    magic, width, height, maxval = tokens
    if maxval != 255:
        raise ConfigError(f"{path}: header: maxval is {maxval} (expected 255, an 8-bit image).")
    if magic == b"P5":
        pixels = np.frombuffer(blob[end:], dtype=np.uint8)
    else:
        pixels = _ascii_raster(path, blob[end:])
    if pixels.size != width * height:
        raise ConfigError(
            f"{path}: raster: has {pixels.size} pixels (expected {width} x {height} = "
            f"{width * height} from the header)."
        )
    return pixels.reshape(height, width).copy()


def _header(path: Path, blob: bytes) -> tuple[tuple[bytes, int, int, int], int]:
    """The four header fields and the offset of the first raster byte."""
    fields: list[bytes] = []
    pos = 0
    while len(fields) < 4:
        while pos < len(blob) and blob[pos] in _WHITESPACE:
            pos += 1
        if pos < len(blob) and blob[pos] == ord("#"):
            # A comment runs to the end of its line and may sit between any two fields.
            while pos < len(blob) and blob[pos] not in b"\r\n":
                pos += 1
            continue
        start = pos
        while pos < len(blob) and blob[pos] not in _WHITESPACE and blob[pos] != ord("#"):
            pos += 1
        if start == pos:
            names = ("magic number", "width", "height", "maxval")
            raise ConfigError(f"{path}: header: ends before the {names[len(fields)]}.")
        fields.append(blob[start:pos])
    if fields[0] not in (b"P5", b"P2"):
        magic = fields[0].decode("latin-1")
        raise ConfigError(
            f"{path}: header: magic number {magic!r} is not a greyscale PGM (expected P5 or P2)."
        )
    numbers = [
        _positive(path, name, raw)
        for name, raw in zip(("width", "height", "maxval"), fields[1:], strict=True)
    ]
    # Exactly one whitespace byte separates maxval from a binary raster.
    return (fields[0], numbers[0], numbers[1], numbers[2]), pos + 1


def _positive(path: Path, name: str, raw: bytes) -> int:
    if not raw.isdigit() or int(raw) == 0:
        text = raw.decode("latin-1")
        raise ConfigError(f"{path}: header: {name} {text!r} is not a positive integer.")
    return int(raw)


def _ascii_raster(path: Path, body: bytes) -> npt.NDArray[np.uint8]:
    words = body.split()
    if not all(word.isdigit() for word in words):
        raise ConfigError(f"{path}: raster: a P2 pixel is not a non-negative integer.")
    values = np.array([int(word) for word in words], dtype=np.int64)
    if values.size and values.max() > 255:
        raise ConfigError(f"{path}: raster: a P2 pixel is {values.max()} (expected 0..255).")
    return values.astype(np.uint8)
