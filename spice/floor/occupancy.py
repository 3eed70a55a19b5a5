"""Occupancy maps in the ROS `map_server` format: a YAML file naming a PGM image.

The conversion follows nav2's `map_io` exactly: a pixel's occupancy is
p = (255 - value) / 255 (value / 255 when `negate` is set); in `trinary` mode
p > occupied_thresh is OCCUPIED, p < free_thresh is FREE and the rest UNKNOWN.
`scale` mode gives the cells in between rint(100 * (p - free) / (occ - free))
and `raw` mode takes the pixel value itself as the cell value (0..100, anything
else UNKNOWN); a PGM has no alpha channel, so scale mode never sees one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt

from spice.errors import ConfigError
from spice.floor._frame import BoolArray, RasterFrame
from spice.floor._pgm import read_pgm
from spice.floor._yaml import YamlValue, parse_flat_yaml

__all__ = ["FREE", "OCCUPIED", "UNKNOWN", "OccupancyMap", "load_map_server"]

#: Cell values as in nav_msgs/OccupancyGrid.
FREE = 0
OCCUPIED = 100
UNKNOWN = -1

_MODES = ("raw", "scale", "trinary")
_REQUIRED = ("image", "resolution", "origin", "negate", "occupied_thresh", "free_thresh")
_KNOWN = (*_REQUIRED, "mode")


@dataclass(frozen=True, eq=False)
class OccupancyMap(RasterFrame):
    """An occupancy grid: int8 cells FREE / OCCUPIED / UNKNOWN (1..99 only in scale mode).

    `data[iy, ix]` is cell (ix, iy); row 0 lies at y = origin y (the image's
    bottom row), unlike the PGM whose first row is the top of the map. The
    array is a read-only copy, so the map is immutable; equality is identity.
    """

    data: npt.NDArray[np.int8]
    resolution: float
    origin: tuple[float, float, float] = (0.0, 0.0, 0.0)
    source: str = "<memory>"

    def __post_init__(self) -> None:
        data = np.array(self.data, dtype=np.int8)
        if data.ndim != 2 or 0 in data.shape:
            raise ValueError(f"occupancy data must be a non-empty 2-D array, not {data.shape}")
        if not (math.isfinite(self.resolution) and self.resolution > 0):
            raise ValueError(f"resolution must be a positive number, not {self.resolution}")
        data.flags.writeable = False
        object.__setattr__(self, "data", data)
        object.__setattr__(self, "origin", tuple(float(v) for v in self.origin))

    @property
    def shape(self) -> tuple[int, int]:
        """(height, width) in cells."""
        return (int(self.data.shape[0]), int(self.data.shape[1]))

    def is_free(self, x: npt.ArrayLike, y: npt.ArrayLike) -> BoolArray:
        """Whether world point (x, y) is in a FREE cell; False off the map."""
        return self.sample(self.data == FREE, x, y)


def load_map_server(yaml_path: str | Path) -> OccupancyMap:
    """Load a `map_server` map (YAML + PGM); the image path is relative to the YAML.

    Every problem (missing file, missing or malformed key, bad PGM) raises one
    ConfigError naming the file, the field and what was expected.
    (`spice.floor.load_map` also reads MovingAI grids.)
    """
    path = Path(yaml_path)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as err:
        reason = err.strerror if isinstance(err, OSError) else "not UTF-8 text"
        raise ConfigError(f"{path}: cannot read the map YAML ({reason}).") from err
    fields = parse_flat_yaml(path, text)
    unknown = sorted(set(fields) - set(_KNOWN))
    if unknown:
        known = ", ".join(sorted(_KNOWN))
        raise ConfigError(f"{path}: {unknown[0]}: is not a map_server key (expected {known}).")
    for key in _REQUIRED:
        if key not in fields:
            raise ConfigError(f"{path}: {key}: is missing (map_server maps need it).")
    image = fields["image"]
    if not isinstance(image, str) or not image:
        raise ConfigError(f"{path}: image: {image!r} is not a file name.")
    mode = fields.get("mode", "trinary")
    if mode not in _MODES:
        expected = ", ".join(_MODES)
        raise ConfigError(f"{path}: mode: {mode!r} is not a map mode (expected one of {expected}).")
    resolution = _number(path, "resolution", fields["resolution"])
    if resolution <= 0:
        raise ConfigError(f"{path}: resolution: {resolution} is not positive (metres per cell).")
    origin = _origin(path, fields["origin"])
    negate = _negate(path, fields["negate"])
    occ = _fraction(path, "occupied_thresh", fields["occupied_thresh"])
    free = _fraction(path, "free_thresh", fields["free_thresh"])
    if free > occ:
        raise ConfigError(f"{path}: free_thresh: {free} is above occupied_thresh {occ}.")
    pixels = read_pgm(path.parent / image)
    cells = _classify(pixels, str(mode), negate=negate, occupied=occ, free=free)
    # The image's first row is the top of the map; array row 0 must be y = origin y.
    return OccupancyMap(cells[::-1], resolution, origin, source=str(path))


def _classify(
    pixels: npt.NDArray[np.uint8], mode: str, *, negate: bool, occupied: float, free: float
) -> npt.NDArray[np.int8]:
    """Cell values from pixel values, by nav2 map_io's rule for `mode`."""
    if mode == "raw":
        # nav2 raw mode ignores negate and keeps 0..100 as they are.
        valid = pixels <= OCCUPIED
        return np.where(valid, pixels, UNKNOWN).astype(np.int8)
    shade = pixels.astype(np.float64) / 255.0
    p = shade if negate else 1.0 - shade
    cells = np.full(pixels.shape, UNKNOWN, dtype=np.int8)
    if mode == "scale":
        ratio = (p - free) / (occupied - free) if occupied > free else np.zeros_like(p)
        cells = np.rint(ratio * 100.0).astype(np.int8)
    cells[p > occupied] = OCCUPIED
    cells[p < free] = FREE
    return cells


def _number(path: Path, key: str, value: YamlValue) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise ConfigError(f"{path}: {key}: {value!r} is not a finite number.")
    return float(value)


def _fraction(path: Path, key: str, value: YamlValue) -> float:
    number = _number(path, key, value)
    if not 0.0 <= number <= 1.0:
        raise ConfigError(f"{path}: {key}: {number} is outside 0..1 (a probability).")
    return number


def _origin(path: Path, value: YamlValue) -> tuple[float, float, float]:
    if not isinstance(value, list) or len(value) != 3:
        raise ConfigError(f"{path}: origin: {value!r} is not a list [x, y, yaw].")
    x, y, yaw = (_number(path, "origin", v) for v in value)
    return (x, y, yaw)


def _negate(path: Path, value: YamlValue) -> bool:
    # map_saver writes 0 or 1; true/false is accepted as the same thing.
    if value in (0, 1) and not isinstance(value, float):
        return bool(value)
    raise ConfigError(f"{path}: negate: {value!r} is not 0 or 1.")
