"""`spice render`: GIF and MP4 frames that follow the log, frame counts, safe outputs, errors."""

from __future__ import annotations

import itertools
import math
import os
from pathlib import Path

import av
import numpy as np
import pytest
from PIL import Image, ImageSequence

from spice.cli import main
from spice.events import Event, Pose, QueueMoved, StateChanged
from spice.log import LogReader
from spice.report import read_snapshot
from spice.report._animation import STATE_COLOURS, FloorAnimation
from spice.report._floorfold import FloorFold, floor_frames
from spice.report.render import floor_animation, frame_times

S = 1_000_000_000
#: The window the tests render: 60 s of run time at 6x and 5 fps, 50 frames.
WINDOW = ["--from", "10", "--to", "70", "--speed", "6", "--fps", "5", "--dpi", "40"]


@pytest.fixture(scope="module")
def run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("render") / "stap-3.mcap"
    args = ["run", "--strategy", "stap", "--carriers", "3", "--duration", "90", "-o", str(path)]
    assert main(args) == 0
    return path


@pytest.fixture(scope="module")
def gif(run: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("gif") / "run.gif"
    assert main(["render", str(run), "-o", str(out), *WINDOW, "--no-progress"]) == 0
    return out


def gif_frames(path: Path) -> list[np.ndarray]:
    with Image.open(path) as image:
        assert image.format == "GIF"
        return [np.asarray(frame.convert("RGB")) for frame in ImageSequence.Iterator(image)]


def one_error_line(capsys: pytest.CaptureFixture[str]) -> str:
    err = capsys.readouterr().err
    assert err.endswith("\n") and err.count("\n") == 1, err
    assert err.startswith("spice: error: ")
    return err


def pixel(animation: FloorAnimation, x: float, y: float) -> tuple[int, int]:
    """(row, column) of the world point (x, y) in a frame."""
    px, py = animation.ax.transData.transform((x, y))
    return animation.size[1] - 1 - math.floor(py), math.floor(px)


def nearest_state(rgb: np.ndarray) -> str:
    colours = {s: np.array(Image.new("RGB", (1, 1), c).getpixel((0, 0))) for s, c in
               STATE_COLOURS.items()}  # fmt: skip
    return min(colours, key=lambda s: float(np.abs(colours[s] - rgb.astype(int)).sum()))


def test_a_gif_of_a_60_s_window_has_frames_that_change(
    gif: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    frames = gif_frames(gif)
    assert len(frames) == 50
    with Image.open(gif) as image:  # 50 frames of 1/5 s: 10 s of video
        assert [f.info["duration"] for f in ImageSequence.Iterator(image)] == [200] * 50
    assert all(f.shape == frames[0].shape for f in frames)
    # Every frame differs from the one before, and not only in the clock's corner:
    # the floor's left half (no clock there) changes over the window too.
    assert all((a != b).any() for a, b in itertools.pairwise(frames))
    left = frames[0].shape[1] // 3
    changed = [(a[:, :left] != b[:, :left]).any() for a, b in itertools.pairwise(frames)]
    assert sum(changed) >= 25


def test_each_carrier_is_drawn_where_the_log_puts_it_in_its_state_colour(
    run: Path, gif: Path
) -> None:
    frames = gif_frames(gif)
    times = frame_times(10, 70, 6, 5)
    with LogReader(run) as log:
        animation = floor_animation(log, 6, 40)
        floor = list(floor_frames(log, times, [ws.id for ws in animation.scene.workstations]))
    hits, misses, spots = 0, 0, {}
    for index, (frame, state) in enumerate(zip(frames, floor, strict=True)):
        for at in state.snapshot.carriers:
            # Behind the centre: the heading tick runs from the centre forward.
            x, y = at.x - 0.1 * math.cos(at.theta), at.y - 0.1 * math.sin(at.theta)
            row, col = pixel(animation, x, y)
            if at.state in STATE_COLOURS and nearest_state(frame[row, col]) == at.state:
                hits += 1
                spots.setdefault(at.carrier, []).append((index, at.x, at.y))
            else:
                misses += 1
    assert hits >= 100 and misses <= hits // 20, (hits, misses)
    # A carrier seen in two frames metres apart: its drawn position moved with it.
    moved = max(math.dist(a[1:], b[1:]) for seen in spots.values() for a in seen for b in seen)
    assert moved > 1.0


def test_an_mp4_decodes_with_the_expected_frames_and_is_the_same_each_time(
    run: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    first, second = tmp_path / "a.mp4", tmp_path / "b.mp4"
    for out in (first, second):
        assert main(["render", str(run), "-o", str(out), *WINDOW, "--no-progress"]) == 0
    line = capsys.readouterr().out.splitlines()[-1]
    assert line.startswith(f"wrote {second}: 50 frames at 5 fps, 10.0 s of video")
    assert "frames/s)" in line
    assert first.read_bytes() == second.read_bytes()
    with av.open(str(first)) as container:
        stream = container.streams.video[0]
        assert stream.codec_context.name == "h264"
        decoded = [f.to_ndarray(format="rgb24") for f in container.decode(video=0)]
    assert len(decoded) == 50
    assert decoded[0].shape[0] % 2 == 0 and decoded[0].shape[1] % 2 == 0
    assert np.abs(decoded[0].astype(int) - decoded[-1].astype(int)).mean() > 0.5


def test_the_same_render_gives_the_same_gif(run: Path, gif: Path, tmp_path: Path) -> None:
    again = tmp_path / "again.gif"
    assert main(["render", str(run), "-o", str(again), *WINDOW, "--no-progress"]) == 0
    assert again.read_bytes() == gif.read_bytes()


@pytest.mark.parametrize(
    ("args", "frames"),
    [
        (["--from", "10", "--to", "40", "--speed", "6", "--fps", "5"], 25),  # half the window
        (["--from", "10", "--to", "70", "--speed", "12", "--fps", "5"], 25),  # twice the speed
        (["--from", "10", "--to", "70", "--speed", "6", "--fps", "2"], 20),  # fewer per second
        (["--speed", "25", "--fps", "2"], 8),  # the whole run, 100.5 s: 8.04 frames
    ],
)
def test_from_to_speed_and_fps_set_the_frame_count(
    run: Path, tmp_path: Path, args: list[str], frames: int
) -> None:
    out = tmp_path / "count.gif"
    assert main(["render", str(run), "-o", str(out), "--dpi", "20", "--no-progress", *args]) == 0
    assert len(gif_frames(out)) == frames


def test_frame_times_step_run_time_by_speed_over_fps() -> None:
    times = frame_times(10, 70, 4, 10)
    assert len(times) == 150 and times[0] == 10 * S
    assert set(np.diff(times)) == {S * 4 // 10}
    assert len(frame_times(0, 60, 1, 10)) == 600  # 60 * 10 / 1 is not 599.999...
    assert frame_times(5, 5.05, 1, 10) == [5 * S]  # shorter than a frame: one frame


@pytest.mark.parametrize(
    ("args", "expected"),
    [
        (["-o", "{tmp}/run.avi"], ".gif or .mp4"),
        (["-o", "{tmp}/run"], ".gif or .mp4"),
        (["--from", "200"], "--from 200: the run lasts 0 to 100.5 s"),
        (["--to", "-1"], "--to -1"),
        (["--from", "50", "--to", "40"], "expected --from before --to"),
        (["--speed", "0"], "--speed 0: expected a positive factor"),
        (["--speed", "-2"], "--speed -2"),
        (["--speed", "nan"], "--speed nan"),
        (["--fps", "0"], "--fps 0: expected 1 to 50"),
        (["--fps", "60"], "--fps 60: expected 1 to 50 frames per second for .gif"),
        (["--dpi", "5"], "--dpi 5"),
        (["--speed", "1e-6"], "expected at most"),
        (["-o", "/dev/null"], ".gif or .mp4"),
        (["-o", "{tmp}/no/such/run.gif"], "does not exist"),
    ],
)
def test_bad_inputs_are_one_line(
    run: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str], args: list[str], expected: str
) -> None:
    out = ["-o", str(tmp_path / "x.gif")]
    args = [a.replace("{tmp}", str(tmp_path)) for a in args]
    assert main(["render", str(run), *out, *args, "--no-progress"]) == 2
    assert expected in one_error_line(capsys)
    assert sorted(os.listdir(tmp_path)) == []  # nothing written, no temporary left


def test_an_output_that_is_not_a_regular_file_is_refused(
    run: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    device = tmp_path / "null.gif"
    device.symlink_to(os.devnull)
    folder = tmp_path / "folder.mp4"
    folder.mkdir()
    for out in (device, folder):
        assert main(["render", str(run), "-o", str(out), *WINDOW, "--no-progress"]) == 2
        assert f"-o {out}: is not a regular file" in one_error_line(capsys)
    assert sorted(os.listdir(tmp_path)) == ["folder.mp4", "null.gif"]
    assert device.is_symlink() and not any(folder.iterdir())


def test_a_missing_log_is_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["render", str(tmp_path / "none.mcap"), "-o", str(tmp_path / "x.gif")]) == 2
    assert "none.mcap" in one_error_line(capsys)


def test_an_output_is_replaced_only_once_the_render_is_complete(
    run: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    out = tmp_path / "run.mp4"
    out.write_bytes(b"the old video")
    drawn = 0
    real_draw = FloorAnimation.draw

    def failing_draw(self: FloorAnimation, frame: object) -> np.ndarray:
        nonlocal drawn
        drawn += 1
        if drawn == 10:
            raise KeyboardInterrupt
        return real_draw(self, frame)  # type: ignore[arg-type]

    monkeypatch.setattr(FloorAnimation, "draw", failing_draw)
    assert main(["render", str(run), "-o", str(out), *WINDOW, "--no-progress"]) == 130
    assert out.read_bytes() == b"the old video"
    assert sorted(os.listdir(tmp_path)) == ["run.mp4"]  # the temporary is gone
    monkeypatch.setattr(FloorAnimation, "draw", real_draw)
    assert main(["render", str(run), "-o", str(out), *WINDOW, "--no-progress"]) == 0
    assert out.read_bytes().startswith(b"\0\0\0") and oct(out.stat().st_mode)[-3:] == "644"


def test_the_fold_gives_the_snapshots_read_snapshot_gives(run: Path) -> None:
    with LogReader(run) as log:
        stations = {"lid_cell", "drill_cell", "fuses_cell", "back_cover_cell"}
        times = [0, 5 * S, 31 * S + 7, 55 * S, 55 * S + 100_000_000, 90 * S, 100 * S]
        folded = [f.snapshot for f in floor_frames(log, times, stations)]
        for t_ns, snapshot in zip(times, folded, strict=True):
            expected = read_snapshot(log, t_ns, stations)
            assert snapshot.carriers == expected.carriers, t_ns
            assert (snapshot.step, snapshot.stations) == (expected.step, expected.stations)
            assert sorted(snapshot.trails) == sorted(expected.trails)
            for carrier, trail in expected.trails.items():
                assert np.array_equal(snapshot.trails[carrier].t_ns, trail.t_ns)
                assert np.array_equal(snapshot.trails[carrier].x, trail.x)
    assert any(s.carriers for s in folded) and any(c.plan for s in folded for c in s.carriers)


def test_the_fold_keeps_where_dynamic_queue_points_moved() -> None:
    events: list[Event] = [
        StateChanged(t_ns=0, source="lid_cell", old="STARTUP", new="READY_FOR_ROBOT"),
        QueueMoved(t_ns=S, source="queues", workstation="lid_cell", slot=1, x=1, y=2, theta=0),
        Pose(t_ns=S, source="sim", carrier="polybot01", x=3.0, y=1.0, theta=0.5),
        QueueMoved(
            t_ns=2 * S, source="queues", workstation="lid_cell", slot=1, x=1.5, y=2, theta=1
        ),
    ]
    fold = FloorFold(["lid_cell"])
    for event in events[:3]:
        fold.apply(event)
    at_1 = fold.frame(S)
    fold.apply(events[3])
    at_2 = fold.frame(2 * S)
    assert [(q.x, q.theta) for q in at_1.queue_points] == [(1, 0)]
    assert [(q.x, q.theta) for q in at_2.queue_points] == [(1.5, 1)]
    assert at_2.snapshot.stations == {"lid_cell": "READY_FOR_ROBOT"}
    assert [c.carrier for c in at_2.snapshot.carriers] == ["polybot01"]


def test_gif_delays_add_up_to_the_video_and_repeated_frames_still_count(tmp_path: Path) -> None:
    from spice.report._video import open_writer

    rng = np.random.default_rng(3)
    frames = [rng.integers(0, 255, (12, 16, 3), dtype=np.uint8) for _ in range(15)]
    frames.insert(5, frames[4].copy())  # a frame like the one before: nothing changed
    out = tmp_path / "delays.gif"
    writer = open_writer("gif", out, 8, (16, 12), [(255, 0, 0)])
    for frame in frames:
        writer.add(frame)
    writer.close()
    with Image.open(out) as image:
        delays = [f.info["duration"] for f in ImageSequence.Iterator(image)]
    assert len(delays) == 16 and sum(delays) == 2000  # 16 frames at 8 fps: 2 s
    assert set(delays) == {120, 130}  # 12.5 hundredths each, rounded in turn
    decoded = gif_frames(out)
    assert (decoded[5] == decoded[4]).all() and (decoded[6] != decoded[5]).any()


def test_dynamic_queue_points_are_drawn_where_they_moved(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from spice.log import LogWriter
    from spice.report._animation import _DYNAMIC_QUEUE

    events: list[Event] = [
        Pose(t_ns=i * S // 10, source="sim", carrier="polybot01", x=4.25, y=1.25, theta=1.6)
        for i in range(31)
    ]
    events.insert(10, QueueMoved(t_ns=S, source="queues", workstation="lid_cell", slot=0,
                                 x=3.0, y=1.0, theta=0.0))  # fmt: skip
    log = tmp_path / "dq.mcap"
    with LogWriter(log) as writer:
        for event in events:
            writer.write(event)
    out = tmp_path / "dq.gif"
    args = ["render", str(log), "-o", str(out), "--scenario", "lab", "--fps", "2", "--dpi", "80"]
    assert main([*args, "--no-progress"]) == 0
    frames = gif_frames(out)  # at 0, 0.5, ..., 2.5 s
    with LogReader(log) as reader:
        animation = floor_animation(reader, 1, 80, "lab")
    row, col = pixel(animation, 3.0 + 0.22, 1.0)  # the ring's rightmost point
    blue = np.array(Image.new("RGB", (1, 1), _DYNAMIC_QUEUE).getpixel((0, 0)))

    def ring_drawn(frame: np.ndarray) -> bool:
        near = frame[row - 2 : row + 3, col - 2 : col + 3].reshape(-1, 3).astype(int)
        return bool((np.abs(near - blue).sum(axis=1) < 60).any())

    assert [ring_drawn(f) for f in frames] == [False, False, True, True, True, True]
