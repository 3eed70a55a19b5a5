"""Writing frames as a video: GIF through Pillow, MP4 (H.264) through PyAV.

Both write frame by frame to a temporary file beside the output, which
replaces the output only once complete (`atomic_output`): a render that fails
or is interrupted leaves the old file as it was, and nothing half-written.

The GIF is streamed too (Pillow's `save_all` keeps every frame in memory
until the end): one global palette from the first frame, which holds the
legend and so every colour a frame uses, and each later frame as the
rectangle that changed. A frame's delay is in GIF's hundredths of a second,
rounded so that the delays add up to the video's length.

PyAV rather than imageio with imageio-ffmpeg: it encodes in the process
through FFmpeg's libraries (its wheel bundles them, libx264 included), so
there is no ffmpeg binary to find or pipe to, its wheel is half the size,
and it decodes as well, which the tests use.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterator, Sequence
from fractions import Fraction
from pathlib import Path
from typing import Literal, Protocol

import numpy as np
import numpy.typing as npt

from spice.errors import UsageError

__all__ = [
    "MAX_FPS",
    "VIDEO_FORMATS",
    "VideoFormat",
    "VideoWriter",
    "atomic_output",
    "check_output",
    "open_writer",
    "video_format",
]

VideoFormat = Literal["gif", "mp4"]
#: Output formats, chosen by the file's extension.
VIDEO_FORMATS: tuple[VideoFormat, ...] = ("gif", "mp4")
#: GIF delays are hundredths of a second, and viewers slow anything under 2 to 10.
MAX_FPS: dict[VideoFormat, int] = {"gif": 50, "mp4": 60}
_COMMON = 160  # palette entries for the commonest colours; a median cut picks the rest


class VideoWriter(Protocol):
    """Takes RGB frames of one size in order; `close` finishes the file."""

    def add(self, rgb: npt.NDArray[np.uint8]) -> None: ...

    def close(self) -> None: ...


def video_format(path: Path) -> VideoFormat:
    """The format of `path` from its extension; UsageError if it is neither .gif nor .mp4."""
    suffix = path.suffix.lower()
    for fmt in VIDEO_FORMATS:
        if suffix == f".{fmt}":
            return fmt
    raise UsageError(
        f"-o {path}: cannot tell the format from {path.suffix or 'no extension'!r}; "
        "end the name in .gif or .mp4."
    )


def check_output(path: Path) -> None:
    """Refuse an output that is not a regular file (a device, a folder) or has no folder."""
    if path.exists() and not path.is_file():
        raise UsageError(f"-o {path}: is not a regular file; name a .gif or .mp4 file to write.")
    if not path.parent.is_dir():
        raise UsageError(f"-o {path}: the folder {path.parent} does not exist; create it first.")


@contextlib.contextmanager
def atomic_output(path: Path) -> Iterator[Path]:
    """A temporary path beside `path`, renamed to it when the block ends without error."""
    check_output(path)
    fd, name = tempfile.mkstemp(prefix=f".{path.name}.", suffix=path.suffix, dir=path.parent)
    os.close(fd)
    temporary = Path(name)
    try:
        yield temporary
        temporary.chmod(0o644)  # mkstemp's 0600 is for secrets, not videos
        os.replace(temporary, path)
    finally:
        temporary.unlink(missing_ok=True)


def open_writer(
    fmt: VideoFormat,
    path: Path,
    fps: int,
    size: tuple[int, int],
    colours: Sequence[tuple[int, int, int]] = (),
) -> VideoWriter:
    """A writer of `fmt` to `path` for frames of `size` (width, height) at `fps`;
    a GIF's palette holds `colours` exactly."""
    if fmt == "gif":
        return _GifWriter(path, fps, colours)
    return _Mp4Writer(path, fps, size)


class _GifWriter:
    def __init__(self, path: Path, fps: int, colours: Sequence[tuple[int, int, int]]) -> None:
        self._file = path.open("wb")
        self._fps = fps
        self._colours = colours
        self._count = 0
        self._palette: object = None
        self._previous: npt.NDArray[np.uint8] | None = None

    def add(self, rgb: npt.NDArray[np.uint8]) -> None:
        from PIL import GifImagePlugin, Image

        image = Image.fromarray(rgb, "RGB")
        first = self._palette is None
        if self._palette is None:
            self._palette = _palette_of(rgb, self._colours)
        assert isinstance(self._palette, Image.Image)
        indexed = image.quantize(palette=self._palette, dither=Image.Dither.NONE)
        if first:
            header, _ = GifImagePlugin.getheader(indexed, info={"loop": 0, "optimize": False})
            self._file.write(b"".join(header))
        pixels = np.asarray(indexed)
        box = _changed_box(self._previous, pixels)
        self._previous = pixels
        part = indexed.crop(box)
        delay = self._delay_ms(self._count)
        self._count += 1
        chunks = GifImagePlugin.getdata(part, offset=box[:2], duration=delay)
        self._file.write(b"".join(bytes(chunk) for chunk in chunks))

    def _delay_ms(self, index: int) -> int:
        """This frame's delay: whole hundredths of a second adding up to index / fps."""
        hundredths = round(100 * (index + 1) / self._fps) - round(100 * index / self._fps)
        return 10 * hundredths

    def close(self) -> None:
        if not self._file.closed:
            self._file.write(b";")  # the trailer
            self._file.close()


def _palette_of(rgb: npt.NDArray[np.uint8], keys: Sequence[tuple[int, int, int]]) -> object:
    """A palette image: the `keys`, the frame's commonest colours, a median cut's spread.

    The keys (states, carriers) stay exact though a frame may show one on a few
    pixels of the legend only; the commonest colours are the solid fills (map,
    workstations); the median cut adds the thin lines' colours. Anti-aliased
    edges take the nearest.
    """
    from PIL import Image

    colours, counts = np.unique(rgb.reshape(-1, 3), axis=0, return_counts=True)
    common = colours[np.argsort(-counts, kind="stable")[:_COMMON]]
    cut = Image.fromarray(rgb, "RGB").quantize(256 - _COMMON, method=Image.Quantize.MEDIANCUT)
    spread = np.frombuffer(bytes(cut.getpalette() or []), np.uint8).reshape(-1, 3)
    chosen: dict[tuple[int, ...], None] = {}  # a dict: ordered, without repeats
    for colour in (*keys, *map(tuple, common), *map(tuple, spread)):
        chosen.setdefault(tuple(int(c) for c in colour))
    palette = Image.new("P", (1, 1))
    palette.putpalette(np.array(list(chosen)[:256], np.uint8).tobytes())
    return palette


def _changed_box(
    before: npt.NDArray[np.uint8] | None, after: npt.NDArray[np.uint8]
) -> tuple[int, int, int, int]:
    """(left, top, right, bottom) of what changed; a single pixel when nothing did, so the
    frame is still there (a GIF reader counts it, and its delay)."""
    height, width = after.shape
    if before is None:
        return 0, 0, width, height
    rows = np.flatnonzero((before != after).any(axis=1))
    if rows.size == 0:
        return 0, 0, 1, 1
    cols = np.flatnonzero((before[rows[0] : rows[-1] + 1] != after[rows[0] : rows[-1] + 1]).any(0))
    return int(cols[0]), int(rows[0]), int(cols[-1]) + 1, int(rows[-1]) + 1


class _Mp4Writer:
    def __init__(self, path: Path, fps: int, size: tuple[int, int]) -> None:
        import av

        # faststart: the index ahead of the frames, so a browser plays it while loading.
        self._container = av.open(
            str(path), mode="w", format="mp4", options={"movflags": "+faststart"}
        )
        stream = self._container.add_stream("libx264", rate=Fraction(fps))
        # 4:2:0 halves the chroma both ways, so H.264 wants even sides: a last odd
        # row or column is cropped.
        self._width, self._height = size[0] // 2 * 2, size[1] // 2 * 2
        stream.width, stream.height = self._width, self._height
        stream.pix_fmt = "yuv420p"  # what every player decodes
        stream.options = {"crf": "20", "preset": "medium"}
        self._stream = stream
        self._count = 0

    def add(self, rgb: npt.NDArray[np.uint8]) -> None:
        import av

        frame = av.VideoFrame.from_ndarray(
            np.ascontiguousarray(rgb[: self._height, : self._width]), format="rgb24"
        )
        frame.pts = self._count
        self._count += 1
        for packet in self._stream.encode(frame):
            self._container.mux(packet)

    def close(self) -> None:
        for packet in self._stream.encode(None):  # flush the encoder's delayed frames
            self._container.mux(packet)
        self._container.close()
