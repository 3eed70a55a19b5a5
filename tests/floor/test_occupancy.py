"""Loading map_server maps: the real lab maps, the trinary rule, PGM flavours, bad input."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from spice.errors import ConfigError
from spice.floor import FREE, OCCUPIED, UNKNOWN, OccupancyMap, load_map
from tests.floor.conftest import MAPS

YAML = """image: tiny.pgm
mode: {mode}
resolution: 0.1
origin: [1.0, -2.0, 0]
negate: {negate}
occupied_thresh: 0.65
free_thresh: 0.25
"""


def write_pgm(path: Path, pixels: np.ndarray, magic: str = "P5") -> None:
    """Write `pixels` (row 0 = top) as a PGM with a comment in the header."""
    height, width = pixels.shape
    header = f"{magic}\n# written by a test\n{width} {height}\n255\n".encode()
    if magic == "P5":
        path.write_bytes(header + pixels.astype(np.uint8).tobytes())
    else:
        rows = "\n".join(" ".join(str(v) for v in row) for row in pixels)
        path.write_bytes(header + rows.encode() + b"\n")


def tiny_map(
    tmp_path: Path, pixels: np.ndarray, *, mode: str = "trinary", negate: int = 0, magic: str = "P5"
) -> OccupancyMap:
    write_pgm(tmp_path / "tiny.pgm", pixels, magic)
    (tmp_path / "tiny.yaml").write_text(YAML.format(mode=mode, negate=negate))
    return load_map(tmp_path / "tiny.yaml")


def test_lab_map_size_and_resolution(lab_map: OccupancyMap) -> None:
    assert lab_map.shape == (129, 191)
    assert (lab_map.width, lab_map.height) == (191, 129)
    assert lab_map.data.dtype == np.int8
    assert lab_map.resolution == 0.05
    assert lab_map.origin == (0.0, 0.0, 0.0)


def test_lab_grid_size_and_resolution(lab_grid_map: OccupancyMap) -> None:
    assert lab_grid_map.shape == (13, 19)
    assert lab_grid_map.resolution == 0.5
    assert set(np.unique(lab_grid_map.data)) == {FREE, OCCUPIED}


def test_lab_map_known_cells(lab_map: OccupancyMap) -> None:
    # The left wall, the corridor between the lid and back cover cells, the unmapped
    # space outside the L's inner corner.
    ix, iy = lab_map.world_to_cell(0.25, 3.0)
    assert lab_map.data[iy, ix] == OCCUPIED
    assert not lab_map.is_free(0.25, 3.0)
    assert lab_map.is_free(2.5, 3.25)
    ix, iy = lab_map.world_to_cell(7.0, 1.5)
    assert lab_map.data[iy, ix] == UNKNOWN
    assert not lab_map.is_free(-1.0, 3.0)  # off the map


def test_lab_map_keeps_every_pixel_class(lab_map: OccupancyMap) -> None:
    # 0 / 205 / 254 pixels of a4_lab.pgm become OCCUPIED / UNKNOWN / FREE one to one.
    values, counts = np.unique(lab_map.data, return_counts=True)
    assert dict(zip(values.tolist(), counts.tolist(), strict=True)) == {
        OCCUPIED: 3949,
        UNKNOWN: 6303,
        FREE: 14387,
    }


def test_free_thresh_025_makes_unknown_free(tmp_path: Path) -> None:
    # The original YAML's free_thresh 0.25 is above p(205) = 0.196, so map_server's own
    # rule loads unknown pixels as FREE; the fixture copy uses 0.196 (see its comment).
    text = (MAPS / "a4_lab.yaml").read_text().replace("free_thresh: 0.196", "free_thresh: 0.25")
    (tmp_path / "a4_lab.yaml").write_text(text.replace("a4_lab.pgm", str(MAPS / "a4_lab.pgm")))
    original = load_map(tmp_path / "a4_lab.yaml")
    assert UNKNOWN not in original.data
    assert (original.data == FREE).sum() == 14387 + 6303


def test_image_row_zero_is_the_top(tmp_path: Path) -> None:
    pixels = np.full((3, 4), 254, dtype=np.uint8)
    pixels[0, 0] = 0  # top-left pixel of the image
    omap = tiny_map(tmp_path, pixels)
    assert omap.data[2, 0] == OCCUPIED  # array row 2 = top of the map
    assert not omap.is_free(1.05, -2.0 + 0.25)  # origin (1, -2), top row is y in [-1.8, -1.7)
    assert omap.is_free(1.05, -2.0 + 0.05)


@pytest.mark.parametrize(
    ("value", "expected"),
    [
        (0, OCCUPIED),
        (89, OCCUPIED),  # p = 0.651 > 0.65
        (90, UNKNOWN),  # p = 0.647
        (191, UNKNOWN),  # p = 0.251
        (192, FREE),  # p = 0.247 < 0.25
        (205, FREE),  # p = 0.196: the 0.25 threshold trap
        (254, FREE),
        (255, FREE),
    ],
)
def test_trinary_thresholds(tmp_path: Path, value: int, expected: int) -> None:
    omap = tiny_map(tmp_path, np.full((2, 2), value, dtype=np.uint8))
    assert (omap.data == expected).all()


def test_negate_swaps_black_and_white(tmp_path: Path) -> None:
    omap = tiny_map(tmp_path, np.array([[0, 255, 128]], dtype=np.uint8), negate=1)
    assert omap.data.tolist() == [[FREE, OCCUPIED, UNKNOWN]]


def test_p2_and_p5_give_the_same_map(tmp_path: Path) -> None:
    pixels = np.random.default_rng(7).choice([0, 205, 254], size=(5, 8)).astype(np.uint8)
    p5 = tiny_map(tmp_path, pixels, magic="P5").data
    p2 = tiny_map(tmp_path, pixels, magic="P2").data
    np.testing.assert_array_equal(p5, p2)


def test_scale_mode(tmp_path: Path) -> None:
    # p = 0.45 is 50 % of the way from free_thresh 0.25 to occupied_thresh 0.65.
    value = round(255 * (1 - 0.45))
    omap = tiny_map(tmp_path, np.array([[0, value, 254]], dtype=np.uint8), mode="scale")
    assert omap.data.tolist() == [[OCCUPIED, 50, FREE]]


def test_raw_mode(tmp_path: Path) -> None:
    omap = tiny_map(tmp_path, np.array([[0, 42, 100, 101, 255]], dtype=np.uint8), mode="raw")
    assert omap.data.tolist() == [[0, 42, 100, UNKNOWN, UNKNOWN]]


def test_map_is_read_only(lab_map: OccupancyMap) -> None:
    with pytest.raises(ValueError, match="read-only"):
        lab_map.data[0, 0] = FREE


@given(
    x=st.floats(-50, 50),
    y=st.floats(-50, 50),
    yaw=st.floats(-math.pi, math.pi),
    resolution=st.sampled_from([0.05, 0.1, 0.5]),
)
def test_world_cell_roundtrip(x: float, y: float, yaw: float, resolution: float) -> None:
    omap = OccupancyMap(np.zeros((4, 4), dtype=np.int8), resolution, (1.5, -0.5, yaw))
    ix, iy = omap.world_to_cell(x, y)
    cx, cy = omap.cell_to_world(ix, iy)
    # The centre of the cell holding a point is at most half a diagonal away ...
    assert math.hypot(cx - x, cy - y) <= resolution * math.sqrt(0.5) + 1e-9
    # ... and maps back to the same cell.
    assert omap.world_to_cell(cx, cy) == (ix, iy)


def test_transforms_take_arrays(lab_map: OccupancyMap) -> None:
    ix, iy = np.meshgrid(np.arange(lab_map.width), np.arange(lab_map.height))
    x, y = lab_map.cell_to_world(ix, iy)
    assert lab_map.in_bounds(x, y).all()
    back = lab_map.world_to_cell(x, y)
    np.testing.assert_array_equal(back[0], ix)
    np.testing.assert_array_equal(back[1], iy)
    assert not lab_map.in_bounds([-0.01, 9.56, 1.0], [1.0, 1.0, 6.46]).any()


# --- bad input: one ConfigError line naming the file and the field -----------------------


def bad_map(tmp_path: Path, yaml: str, pgm: bytes | None = None) -> str:
    (tmp_path / "m.yaml").write_text(yaml)
    if pgm is not None:
        (tmp_path / "tiny.pgm").write_bytes(pgm)
    with pytest.raises(ConfigError) as info:
        load_map(tmp_path / "m.yaml")
    message = str(info.value)
    assert "\n" not in message
    assert "m.yaml" in message or "tiny.pgm" in message
    return message


GOOD_YAML = YAML.format(mode="trinary", negate=0)
GOOD_PGM = b"P5 2 1 255\n\x00\xfe"


def test_good_yaml_and_pgm_load(tmp_path: Path) -> None:
    (tmp_path / "m.yaml").write_text(GOOD_YAML)
    (tmp_path / "tiny.pgm").write_bytes(GOOD_PGM)
    assert load_map(tmp_path / "m.yaml").data.tolist() == [[OCCUPIED, FREE]]


def test_missing_yaml(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match=r"nope\.yaml: cannot read the map YAML"):
        load_map(tmp_path / "nope.yaml")


def test_missing_image(tmp_path: Path) -> None:
    assert "cannot read the map image" in bad_map(tmp_path, GOOD_YAML)


@pytest.mark.parametrize("key", ["image", "resolution", "origin", "negate", "free_thresh"])
def test_missing_key(tmp_path: Path, key: str) -> None:
    yaml = "\n".join(line for line in GOOD_YAML.splitlines() if not line.startswith(key))
    assert f"m.yaml: {key}: is missing" in bad_map(tmp_path, yaml, GOOD_PGM)


@pytest.mark.parametrize(
    ("old", "new", "field"),
    [
        ("resolution: 0.1", "resolution: fine", "resolution"),
        ("resolution: 0.1", "resolution: 0", "resolution"),
        ("origin: [1.0, -2.0, 0]", "origin: [1.0, -2.0]", "origin"),
        ("origin: [1.0, -2.0, 0]", "origin: [1.0, x, 0]", "origin"),
        ("negate: 0", "negate: 2", "negate"),
        ("free_thresh: 0.25", "free_thresh: 1.5", "free_thresh"),
        ("free_thresh: 0.25", "free_thresh: 0.7", "free_thresh"),
        ("mode: trinary", "mode: binary", "mode"),
        ("mode: trinary", "mode: trinary\ncolour: red", "colour"),
    ],
)
def test_bad_value(tmp_path: Path, old: str, new: str, field: str) -> None:
    message = bad_map(tmp_path, GOOD_YAML.replace(old, new), GOOD_PGM)
    assert re.search(rf"m\.yaml(:\d+)?: {field}: ", message), message


@pytest.mark.parametrize(
    ("pgm", "expected"),
    [
        (b"P6 2 1 255\n\x00\xfe", "magic number 'P6' is not a greyscale PGM"),
        (b"P5 2", "header: ends before the height"),
        (b"P5 two 1 255\n\x00\xfe", "width 'two' is not a positive integer"),
        (b"P5 2 1 65535\n\x00\xfe", "maxval is 65535 (expected 255"),
        (b"P5 2 1 255\n\x00", "raster: has 1 pixels (expected 2 x 1 = 2"),
        (b"P5 2 1 255\n\x00\xfe\xfe", "raster: has 3 pixels"),
        (b"P2 2 1 255\n0 256\n", "a P2 pixel is 256"),
        (b"P2 2 1 255\n0 x\n", "a P2 pixel is not a non-negative integer"),
    ],
)
def test_bad_pgm(tmp_path: Path, pgm: bytes, expected: str) -> None:
    message = bad_map(tmp_path, GOOD_YAML, pgm)
    assert "tiny.pgm" in message and expected in message
