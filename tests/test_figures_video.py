"""Videos and frame sizes of the simulated runs (labkit.sim.camera): decoded back and measured."""
from fractions import Fraction

import imageio_ffmpeg
import numpy as np
import pytest

from labkit.errors import LabkitError
from labkit.sim.camera import MAX_SIZE, frame_rate, parse_size, write_video


def film(n, w, h):
    """``n`` frames with a white 8x8 square one step further right in each (a clock to read back)."""
    frames = np.zeros((n, h, w, 3), dtype=np.uint8)
    frames[:, :, :, 2] = 90
    for i in range(n):
        frames[i, 8:16, 4 + 4 * i: 12 + 4 * i] = 255
    return frames


def decode(path):
    reader = imageio_ffmpeg.read_frames(str(path))
    meta = next(reader)
    w, h = meta["size"]
    return meta, [np.frombuffer(f, np.uint8).reshape(h, w, 3) for f in reader]


def test_video_decodes_to_the_frames_at_the_simulated_rate(tmp_path):
    frames = film(25, 128, 96)
    fps = frame_rate(4)  # a frame every 4 control steps of 10 ms
    assert fps == 25
    path = write_video(frames, tmp_path / "run.mp4", fps)
    meta, back = decode(path)
    assert meta["codec"].startswith("h264") and meta["size"] == (128, 96)
    assert meta["fps"] == pytest.approx(25.0)
    assert len(back) == 25 and imageio_ffmpeg.count_frames_and_secs(str(path)) == (25, pytest.approx(1.0))
    for i, (sent, got) in enumerate(zip(frames, back)):
        assert np.abs(sent.astype(int) - got).mean() < 3.0, f"frame {i} decodes far from what was sent"
        bright = np.flatnonzero(got[12].min(axis=1) > 200)  # the square's columns on row 12
        assert bright.min() == pytest.approx(4 + 4 * i, abs=1), f"frame {i} is not in its place"


def test_a_fractional_rate_keeps_the_duration(tmp_path):
    """One frame every 3 control steps: 100/3 fps, 30 frames play for 0.9 s of simulated time."""
    path = write_video(film(30, 64, 48), tmp_path / "r.mp4", frame_rate(3))
    n, seconds = imageio_ffmpeg.count_frames_and_secs(str(path))
    assert n == 30 and seconds == pytest.approx(0.9, abs=1e-3)


def test_a_camera_frame_at_640x480_round_trips():
    """A real PyBullet frame of the scene at the size the bench measures."""
    import tempfile
    from pathlib import Path

    from labkit.planning import load_scene
    from labkit.sim.camera import snapshot
    from labkit.sim.world import build_world

    world = build_world(load_scene())
    try:
        frame = snapshot(world, "overview", *parse_size("640x480"))
    finally:
        world.close()
    assert frame.shape == (480, 640, 3) and frame.std() > 10  # a picture, not a blank
    with tempfile.TemporaryDirectory() as tmp:
        path = write_video([frame, frame[::-1].copy()], Path(tmp) / "v.mp4", Fraction(5))
        meta, back = decode(path)
    assert meta["size"] == (640, 480) and len(back) == 2
    assert np.abs(back[0].astype(int) - frame).mean() < 4.0


def test_mismatched_or_odd_frames_are_refused_and_nothing_is_left(tmp_path):
    with pytest.raises(ValueError, match="a frame of 64x40 among 64x48 frames"):
        write_video([film(1, 64, 48)[0], film(1, 64, 40)[0]], tmp_path / "a.mp4", 10)
    assert not (tmp_path / "a.mp4").exists()
    with pytest.raises(ValueError, match="needs even sides"):
        write_video(film(1, 63, 48), tmp_path / "b.mp4", 10)
    with pytest.raises(ValueError, match="no frames"):
        write_video([], tmp_path / "c.mp4", 10)


@pytest.mark.parametrize("text, size", [("640x480", (640, 480)), (" 1280 X 960 ", (1280, 960)),
                                        ("320×240", (320, 240)), ("16x16", (16, 16))])
def test_sizes_up_to_1280x960_are_accepted(text, size):
    assert parse_size(text) == size


@pytest.mark.parametrize("text, reason", [
    ("1282x960", "up to 1280x960"), ("1280x962", "up to 1280x960"), ("14x16", "from 16x16"),
    ("641x480", "must be even"), ("640", "expected WIDTHxHEIGHT"), ("640x-480", "expected WIDTHxHEIGHT"),
    ("axb", "expected WIDTHxHEIGHT"), ("99999999x2", "expected WIDTHxHEIGHT"), ("", "expected WIDTHxHEIGHT"),
])
def test_bad_sizes_are_labkit_errors(text, reason):
    with pytest.raises(LabkitError, match=reason):
        parse_size(text)
    assert MAX_SIZE == (1280, 960)


def test_frame_rate_is_100_over_n_for_10_ms_steps():
    assert [frame_rate(n) for n in (1, 2, 10, 20)] == [100, 50, 10, 5]
    assert frame_rate(5, period=0.002) == 100
    for bad in (0, -1, 2.5):
        with pytest.raises(LabkitError, match="control steps"):
            frame_rate(bad)


# ----------------------------------------------------------------------------- labkit run --video --size
def labkit(*args):
    import subprocess
    import sys

    return subprocess.run([sys.executable, "-m", "labkit.cli", *args], capture_output=True, text=True)


def test_labkit_run_writes_a_video_that_lasts_as_long_as_the_simulated_run(tmp_path):
    import json

    video = tmp_path / "salad.mp4"
    r = labkit("run", "--task", "E salad@pers", "--out", str(tmp_path / "run"), "--video", str(video),
               "--size", "96x64", "--gif", "--json")
    assert r.returncode == 0, r.stderr
    report = json.loads(r.stdout)
    assert report["success"] and str(video) in report["files"]
    meta, frames = decode(video)
    info = report["video"]
    assert meta["size"] == (96, 64) == tuple(info["size"]) and len(frames) == info["frames"]
    every = info["frame_every"]  # 50 control steps under LABKIT_FAST (10 otherwise)
    assert info["fps"] == pytest.approx(100 / every) and meta["fps"] == pytest.approx(100 / every)
    # a frame at steps 0, every, 2 every, ... and one of the final state: the film covers the simulated time
    assert len(frames) == -(-report["control_steps"] // every) + 1
    assert abs(len(frames) / meta["fps"] - report["sim_seconds"]) <= 2 * every * report["control_period_s"]
    from PIL import Image

    with Image.open(tmp_path / "run" / "run.gif") as gif:
        assert gif.size == (96, 64) and gif.n_frames == len(frames)  # same cadence under LABKIT_FAST


@pytest.mark.parametrize("args, message", [
    (["--size", "1920x1080"], "--size '1920x1080': frames go from 16x16 up to 1280x960 pixels"),
    (["--size", "big"], "--size 'big': expected WIDTHxHEIGHT"),
    (["--video", "run.gif"], "--video 'run.gif': expected a file name ending in .mp4"),
])
def test_labkit_run_refuses_bad_sizes_and_videos_before_running(tmp_path, args, message):
    r = labkit("run", "--task", "task2", "--out", str(tmp_path / "run"), *args)
    assert r.returncode == 2 and r.stderr.startswith(f"labkit: error: {message}"), r.stderr
    assert "Traceback" not in r.stderr
    assert not (tmp_path / "run").exists()  # refused before the run, nothing written
