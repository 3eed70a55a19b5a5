"""Animations of runs: the floor over a span of run time as a GIF or an MP4.

`render_run` reads the log once in time order (`floor_frames`), snapshots the
floor at each frame time and draws it on a floor drawn once
(`FloorAnimation`). Frame k shows run time `from + k * speed / fps`: video
time is run time divided by `speed`, one frame per 1/fps of video. The same
log and options give the same frames, and the same file.
"""

from __future__ import annotations

import math
import os
import time
from dataclasses import dataclass
from pathlib import Path

from spice.errors import LogError, UsageError
from spice.events import QueueMoved
from spice.log import LogReader
from spice.progress import progress
from spice.report._animation import FloorAnimation, video_title
from spice.report._floorfold import floor_frames
from spice.report._runview import carrier_order, read_header, resolve_scenario
from spice.report._video import (
    MAX_FPS,
    VideoFormat,
    atomic_output,
    check_output,
    open_writer,
    video_format,
)
from spice.report.floorplot import _stepped

__all__ = ["Rendered", "floor_animation", "frame_times", "render_run"]

_S = 1_000_000_000
#: Past this a render is a mistake (an hour of video at 60 fps), not a wish.
MAX_FRAMES = 216_000


@dataclass(frozen=True)
class Rendered:
    """What `render_run` wrote."""

    path: Path
    frames: int
    fps: int
    from_s: float
    to_s: float
    speed: float
    width: int
    height: int
    bytes: int
    wall_s: float

    @property
    def video_s(self) -> float:
        """The video's length in seconds."""
        return self.frames / self.fps


def render_run(
    log_path: str | os.PathLike[str],
    out: str | os.PathLike[str],
    *,
    from_s: float | None = None,
    to_s: float | None = None,
    speed: float = 1.0,
    fps: int = 10,
    dpi: float = 100.0,
    scenario: str | None = None,
    show_progress: bool = True,
) -> Rendered:
    """Render the run between `from_s` and `to_s` (default: all of it) to `out` (.gif, .mp4).

    Raises UsageError for a bad extension, output, speed, fps, dpi or window,
    before reading more of the log than its time range.
    """
    started = time.perf_counter()
    path = Path(out)
    fmt = video_format(path)
    check_output(path)
    _check_options(fmt, speed, fps, dpi)
    with LogReader(log_path) as log:
        span = log.time_range()
        if span is None:
            raise LogError(f"{log.path}: holds no events, so there is nothing to render.")
        first_s, last_s = _window(span[1] / _S, from_s, to_s)
        times = frame_times(first_s, last_s, speed, fps)
        animation = floor_animation(log, speed, dpi, scenario)
        width, height = animation.size
        stations = [ws.id for ws in animation.scene.workstations]
        with (
            atomic_output(path) as temporary,
            progress(
                total=len(times), desc="render", unit="frame", disable=not show_progress
            ) as bar,
        ):
            writer = open_writer(fmt, temporary, fps, (width, height), animation.key_colours)
            try:
                for frame in floor_frames(log, times, stations):
                    writer.add(animation.draw(frame))
                    bar.update()
            finally:
                writer.close()
    if fmt == "mp4":
        width, height = width // 2 * 2, height // 2 * 2  # what the writer kept
    wall = time.perf_counter() - started
    size = path.stat().st_size
    return Rendered(path, len(times), fps, first_s, last_s, speed, width, height, size, wall)


def floor_animation(
    log: LogReader, speed: float, dpi: float, scenario: str | None = None
) -> FloorAnimation:
    """The animation `render_run` draws the log's frames on (its axes map metres to pixels)."""
    header = read_header(log)
    scene = resolve_scenario(log, header, scenario)
    return FloorAnimation(
        scene,
        carrier_order(scene, header, set()),
        video_title(header, log.path.name, speed),
        dpi,
        stepped=header is not None and _stepped(header.strategy),
        dynamic_queues=log.topics().get(QueueMoved.topic, 0) > 0,
    )


def frame_times(from_s: float, to_s: float, speed: float, fps: int) -> list[int]:
    """Run time in ns of each frame: `from_s + k * speed / fps` for the frames that fit
    in [from_s, to_s] (at least one, at `from_s`)."""
    count = math.floor((to_s - from_s) * fps / speed + 1e-9)  # 1e-9: 60 s * 10 / 1 is 600
    if count > MAX_FRAMES:
        raise UsageError(
            f"--from {from_s:g} --to {to_s:g} at --speed {speed:g} and --fps {fps} is {count} "
            f"frames; expected at most {MAX_FRAMES}: raise --speed or shorten the window."
        )
    step_ns = speed * _S / fps
    start_ns = round(from_s * _S)
    return [start_ns + round(k * step_ns) for k in range(max(count, 1))]


def _check_options(fmt: VideoFormat, speed: float, fps: int, dpi: float) -> None:
    if not (math.isfinite(speed) and speed > 0):
        raise UsageError(f"--speed {speed:g}: expected a positive factor (4 plays 4 s per s).")
    top = MAX_FPS[fmt]
    if not 1 <= fps <= top:
        raise UsageError(f"--fps {fps}: expected 1 to {top} frames per second for .{fmt}.")
    if not (math.isfinite(dpi) and 20 <= dpi <= 600):
        raise UsageError(f"--dpi {dpi:g}: expected 20 to 600 dots per inch.")


def _window(end_s: float, from_s: float | None, to_s: float | None) -> tuple[float, float]:
    """[from, to] in seconds, checked against the run's [0, end]."""
    first = 0.0 if from_s is None else from_s
    last = end_s if to_s is None else to_s
    for flag, value in (("--from", first), ("--to", last)):
        if not 0 <= value <= end_s:  # also refuses NaN
            raise UsageError(
                f"{flag} {value:g}: the run lasts 0 to {end_s:.1f} s; pick a time in it."
            )
    if not first < last:
        raise UsageError(f"--from {first:g} --to {last:g}: expected --from before --to.")
    return first, last
