"""Replay without re-simulating: `hexgait replay FILE.npz --video | --plot` from the recording alone, for a
simulated walk and for a hardware log, and its one-line refusals."""

import os
import subprocess
import sys

import numpy as np
import pytest

from hexgait.controllers.fixed import FixedGait
from hexgait.gait import GaitParameters
from hexgait.recording import Recording, save_recording

FAST = ["--servo", "mx106", "--duration", "1", "--settle-time", "0.5"]


def hexgait(*args, timeout=300):
    return subprocess.run([sys.executable, "-m", "hexgait", *args], capture_output=True, text=True, timeout=timeout)


def _frames(path):
    import imageio.v2 as imageio

    return [frame for frame in imageio.get_reader(path)]


def _no_gl(result):
    if result.returncode != 0 and "cannot render" in result.stderr and not os.environ.get("CI"):
        pytest.skip(f"no off-screen GL on this machine: {result.stderr.strip()}")  # CI installs one and must pass


@pytest.fixture(scope="module")
def walked(tmp_path_factory):
    """A walk recorded with its own video: (recording, video)."""
    folder = tmp_path_factory.mktemp("replay")
    record, video = folder / "walk.npz", folder / "walk.mp4"
    result = hexgait("walk", *FAST, "--terrain", "slope:10", "--record", str(record), "--video", str(video))
    _no_gl(result)
    assert result.returncode == 0, result.stderr
    return record, video


def test_the_replayed_video_has_the_walks_own_frame_count(walked, tmp_path):
    record, video = walked
    replayed = tmp_path / "replay.mp4"
    result = hexgait("replay", str(record), "--video", str(replayed))
    _no_gl(result)
    assert result.returncode == 0, result.stderr
    original, again = _frames(video), _frames(replayed)
    assert len(again) == len(original) == 30
    assert f"({len(original)} frames)" in result.stdout
    assert np.abs(again[-1].astype(float) - original[-1]).mean() < 3  # the same scene, the same pose


def test_the_replayed_plot_is_the_walks_figure(walked, tmp_path):
    record, _ = walked
    plot = tmp_path / "replay.png"
    result = hexgait("replay", str(record), "--plot", str(plot))
    assert result.returncode == 0, result.stderr
    import imageio.v3 as iio

    image = iio.imread(plot)
    assert image.shape[:2] == (800, 1400) and image.std() > 10  # plot_walk's 14 × 8 in at 100 dpi


def test_a_hardware_log_replays_its_joints_with_the_body_standing(tmp_path, robot):
    plan = FixedGait(robot, GaitParameters()).plan(60)
    n = len(plan)
    q = plan.q.reshape(n, 24).copy()
    q[1::3] = np.nan  # ticks without a read
    tau = np.where(np.isnan(q), np.nan, 0.5)
    log = Recording("hardware", 0.05, 20.0, np.arange(n) / 20.0, plan.q.reshape(n, 24), plan.contact, q, tau, tau, tau)
    record = tmp_path / "log.npz"
    save_recording(log, record, robot, {"settings": {"gait": "wave"}, "stop_reason": "finished"})
    plot, video = tmp_path / "log.png", tmp_path / "log.mp4"
    assert hexgait("replay", str(record), "--plot", str(plot)).returncode == 0 and plot.stat().st_size > 10_000
    result = hexgait("replay", str(record), "--video", str(video))
    _no_gl(result)
    assert result.returncode == 0, result.stderr
    import imageio.v2 as imageio

    assert imageio.get_reader(video).get_meta_data()["fps"] == 20  # a frame per tick: in real time
    frames = _frames(video)
    assert len(frames) == 60 and frames[0].std() > 10


@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        (["replay", "missing.npz", "--plot", "x.png"], "missing.npz: no such file"),
        (["replay", "README.md", "--plot", "x.png"], "not a readable .npz recording"),
        (["replay", "README.md"], "give --video FILE.mp4 and/or --plot FILE.png"),
    ],
)
def test_replay_refuses_in_one_line(args, fragment):
    result = hexgait(*args)
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and fragment in lines[0], result.stderr
