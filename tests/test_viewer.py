"""The browser viewer: what it draws (hexgait's kinematics against the simulation's own sensors), the server's
rules (loopback, a port in use refused), the live walk unchanged by being watched, and the pages in a real
headless browser (Debian's chromium driven by Playwright): they load, the 3-D canvas is not blank, and scrubbing
to another time changes the pose. Set HEXGAIT_VIEWER_SCREENSHOT=docs/viewer.png to write the README's picture."""

import io
import os
import shutil
import signal
import socket
import subprocess
import sys
import time
import urllib.request
from dataclasses import fields

import numpy as np
import pytest

from hexgait.controllers.fixed import FixedGait
from hexgait.gait import GaitParameters
from hexgait.recording import Recording, save_recording
from hexgait.replay import read_recording
from hexgait.scenario import effective_parameters, walk_settings
from hexgait.terrain import parse_terrain
from hexgait.viewer.frames import walk_frames
from hexgait.viewer.ground import ground_mesh
from hexgait.viewer.traces import uplot_data
from hexgait.walk import simulate_walk

FAST = {"servo": "mx106", "duration": 1.0, "settle_time": 0.5}
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
CHROMIUM_ARGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--enable-unsafe-swiftshader",  # WebGL in software: no GPU here
    "--use-angle=swiftshader",
]


def hexgait(*args, timeout=300):
    return subprocess.run([sys.executable, "-m", "hexgait", *args], capture_output=True, text=True, timeout=timeout)


@pytest.fixture(scope="module")
def recording_file(tmp_path_factory, robot):
    path = tmp_path_factory.mktemp("viewer") / "walk.npz"
    result = simulate_walk(robot, walk_settings({**FAST, "gait": "tripod"}))
    meta = {"settings": effective_parameters({**FAST, "gait": "tripod"}), "metrics": result.summary()}
    save_recording(result.recording, path, robot, meta)
    return path


@pytest.fixture(scope="module")
def hardware_file(tmp_path_factory, robot):
    """A hardware log as the walker writes it: a row per tick, no body pose, the state read every other tick."""
    path = tmp_path_factory.mktemp("viewer") / "log.npz"
    plan = FixedGait(robot, GaitParameters()).plan(40)
    n = len(plan)
    q_target = plan.q.reshape(n, 24)
    q = q_target.copy()
    q[1::2] = np.nan
    zeros = np.where(np.isnan(q), np.nan, 0.0)
    log = Recording("hardware", 0.05, 20.0, np.arange(n) / 20.0, q_target, plan.contact, q, zeros, zeros, zeros)
    save_recording(log, path, robot, {"settings": {"gait": "wave"}, "stop_reason": "finished"})
    return path


def test_the_kinematics_put_the_feet_where_the_simulation_measured_them(recording_file):
    walk = read_recording(recording_file)
    frames = walk_frames(walk)
    recording = walk.recording
    rows = np.searchsorted(recording.t, frames.t)
    np.testing.assert_allclose(frames.joints[:, :, -1], recording.foot_pos[rows], atol=2e-4)
    np.testing.assert_allclose(frames.com, recording.com[rows])
    assert len(frames) == 31  # 1 s at 30 frames per second, and the last sample
    assert frames.contact.any(axis=1).all() and (frames.force[~frames.contact] == 0).all()
    support = frames.support[0]
    assert sorted(support[support >= 0]) == sorted(np.flatnonzero(frames.contact[0]))


def test_a_hardware_log_stands_at_its_body_height_with_its_planned_contacts(hardware_file):
    walk = read_recording(hardware_file)
    frames = walk_frames(walk)
    assert len(frames) == 40 and np.allclose(frames.body_pos, [0, 0, 0.0625])
    feet = frames.joints[:, :, -1]
    np.testing.assert_allclose(feet[frames.contact][:, 2], 0.0, atol=1e-9)  # the support feet on the ground
    assert np.array_equal(frames.contact, walk.recording.contact_planned)
    assert np.all(np.isfinite(frames.joints)) and (frames.force == 0).all()


def test_the_ground_mesh_is_the_terrain():
    slope = parse_terrain("slope:20")
    mesh = ground_mesh(slope, np.zeros((1, 3)))
    np.testing.assert_allclose(mesh.vertices[:, 2], mesh.vertices[:, 0] * np.tan(np.radians(20)))
    rough = parse_terrain("rough:0.05:3")
    mesh = ground_mesh(rough, np.zeros((1, 3)))
    half_x, half_y = rough.half_extent
    col = np.rint((mesh.vertices[:, 0] + half_x) / rough.grid_spacing).astype(int)
    row = np.rint((mesh.vertices[:, 1] + half_y) / rough.grid_spacing).astype(int)
    np.testing.assert_allclose(mesh.vertices[:, 2], rough.heights[row, col], atol=1e-12)
    assert mesh.faces.max() < len(mesh.vertices)


@pytest.mark.parametrize("text", ["curb:0.1", "stairs:0.06:0.15", "blocks:0.05:0.2:1"])
def test_the_ground_mesh_draws_boxes_with_vertical_sides(text):
    terrain = parse_terrain(text)
    mesh = ground_mesh(terrain, np.array([[0.0, 0.0, 0.1], [0.3, 0.1, 0.1]]))
    assert mesh.faces.max() < len(mesh.vertices)
    triangles = mesh.vertices[mesh.faces]  # (f, 3, 3)
    normal = np.cross(triangles[:, 1] - triangles[:, 0], triangles[:, 2] - triangles[:, 0])
    normal /= np.linalg.norm(normal, axis=-1, keepdims=True)
    flat = np.isclose(np.abs(normal[:, 2]), 1.0, atol=1e-9)
    assert np.all(flat | np.isclose(normal[:, 2], 0.0, atol=1e-9))  # tops and sides only: no ramp anywhere
    # Every horizontal face is at the ground's altitude at its middle: a box's top, or the floor beside the boxes.
    middle = triangles[flat].mean(axis=1)
    tops = terrain.height_at(middle[:, 0], middle[:, 1])
    on_floor = np.isclose(middle[:, 2], 0.0)
    np.testing.assert_allclose(middle[~on_floor, 2], tops[~on_floor], atol=1e-12)
    assert np.any(~on_floor) and np.any(np.isclose(normal[:, 2], 0.0, atol=1e-9))  # boxes, with sides, are shown
    segments = mesh.lines[:, 1] - mesh.lines[:, 0]  # each grid line or box edge level or plumb
    assert np.all(np.isclose(segments[:, 2], 0.0) | np.all(np.isclose(segments[:, :2], 0.0), axis=-1))


def test_the_traces_cursor_is_a_vertical_line_at_the_time_shown(recording_file):
    frames = walk_frames(read_recording(recording_file))
    t, *joints, line = uplot_data(frames, "torque", 10)
    assert len(t) == len(frames) + 2 and t[10] == t[11] == t[12] == frames.t[10]
    assert joints[0][10] == joints[0][12] and np.isfinite([*joints, line]).all()  # uPlot takes no NaN
    assert line[11] == pytest.approx(np.nanmax(frames.torque)) and (np.delete(line, 11) == 0).all()


def test_watching_a_walk_live_does_not_change_it(robot):
    settings = walk_settings(FAST)
    shown = []
    watched = simulate_walk(robot, settings, on_chunk=lambda *piece: shown.append(len(piece[2])), chunk_ticks=7)
    alone = simulate_walk(robot, settings).recording
    watched = watched.recording
    assert shown and max(shown) == 7
    for field in fields(Recording):
        a, b = getattr(watched, field.name), getattr(alone, field.name)
        assert (a is None and b is None) or np.array_equal(a, b), field.name


def test_a_port_in_use_is_refused_in_one_line(recording_file):
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        result = hexgait("view", str(recording_file), "--port", str(port), "--no-browser")
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"error: port {port} on 127.0.0.1 is not available"), result.stderr


@pytest.mark.parametrize(
    ("content", "fragment"),
    [(None, "no such file"), (b"not a zip", "not a readable .npz recording"), ("npz", "not a hexgait recording")],
)
def test_a_file_that_is_not_a_recording_is_refused_in_one_line(tmp_path, content, fragment):
    path = tmp_path / "bad.npz"
    if content == "npz":
        np.savez(path, x=np.zeros(3))
    elif content is not None:
        path.write_bytes(content)
    result = hexgait("view", str(path), "--no-browser")
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and fragment in lines[0], result.stderr


def _serve(*args, ready="viewer at "):
    """Start a serving command, wait for its URL and then for a line starting with ``ready``; return (process,
    url, what it printed)."""
    process = subprocess.Popen(
        [sys.executable, "-m", "hexgait", *args, "--port", "0", "--no-browser"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    deadline, url, printed = time.monotonic() + 240, None, []
    while time.monotonic() < deadline:
        line = process.stdout.readline()
        printed.append(line)
        if line.startswith("viewer at "):
            url = line.split()[2]
        if url and line.strip().startswith(ready):
            return process, url, "".join(printed)
        if process.poll() is not None:
            break
    process.kill()
    raise AssertionError(f"no viewer URL: {process.stderr.read()}")


@pytest.mark.parametrize("command", ["view", "walk"])
def test_view_and_walk_serve_serve_on_the_loopback_until_ctrl_c(recording_file, command):
    args = (
        ["view", str(recording_file)]
        if command == "view"
        else ["walk", "--servo", "mx106", "--duration", "0.5", "--serve"]
    )
    process, url, out = _serve(*args, ready="viewer at " if command == "view" else "walk done; still serving")
    try:
        assert url.startswith("http://127.0.0.1:")
        assert b"<html" in urllib.request.urlopen(url, timeout=30).read().lower()
        process.send_signal(signal.SIGINT)
        _, err = process.communicate(timeout=60)
    finally:
        process.kill()
    assert process.returncode == 0, err
    assert "Traceback" not in err and "viewer stopped" in err
    if command == "walk":
        assert "sum of RMS motor powers" in out  # the walk's own output, and then the viewer keeps serving


def test_html_writes_one_self_contained_page(recording_file, tmp_path):
    page = tmp_path / "walk.html"
    result = hexgait("view", str(recording_file), "--html", str(page))
    assert result.returncode == 0, result.stderr
    text = page.read_text(encoding="utf-8")
    assert "__VISER_EMBED_DATA__" in text and 'id="hexgait-traces"' in text
    assert "http://" not in text.split("__VISER_EMBED_DATA__")[1][:100] and "<script src=" not in text


# The browser: Debian's chromium driven by Playwright's Python API.
def _browser():
    if CHROMIUM is None:
        if os.environ.get("CI"):
            pytest.fail("CI must run the browser tests: .ci/run installs Debian's chromium")
        pytest.skip("no chromium on this machine (Debian: apt-get install chromium; CI installs it)")
    playwright = pytest.importorskip(
        "playwright.sync_api", reason="Playwright is not installed (pip install playwright)"
    )
    return playwright


def _canvas(page):
    """The 3-D canvas as an RGB array."""
    import imageio.v3 as iio

    return iio.imread(io.BytesIO(page.locator("canvas").first.screenshot()))[..., :3].astype(float)


def _settled_canvas(page, tries=20):
    """The canvas once two captures 0.5 s apart agree: software WebGL on a busy machine may still be drawing the
    first frames (the scene, its shadows) seconds after the page loaded."""
    last = _canvas(page)
    for _ in range(tries):
        page.wait_for_timeout(500)
        now = _canvas(page)
        if np.abs(now - last).mean() < 0.01:
            return now
        last = now
    return last


def _open(playwright, url, tmp_path):
    manager = playwright.sync_playwright().start()
    context = manager.chromium.launch_persistent_context(
        str(tmp_path / "profile"),
        executable_path=CHROMIUM,
        args=CHROMIUM_ARGS,
        headless=True,
        viewport={"width": 1280, "height": 800},
    )
    page = context.new_page()
    page.goto(url)
    page.wait_for_selector("canvas", timeout=60_000)
    page.wait_for_timeout(3000)
    for button in page.locator(".mantine-Notification-closeButton").all():  # "software WebGL": no GPU here
        button.click()
    return manager, context, page


def _scrub(page, fraction):
    """Click the timeline's slider at ``fraction`` of its length."""
    box = page.locator(".mantine-Slider-root").first.bounding_box()
    page.mouse.click(box["x"] + fraction * box["width"], box["y"] + box["height"] / 2)
    page.wait_for_timeout(1500)


def _assert_a_picture(image):
    assert image.std() > 10 and len(np.unique(image.reshape(-1, 3), axis=0)) > 50  # not blank


def test_the_served_viewer_in_a_browser(recording_file, tmp_path):
    playwright = _browser()
    from hexgait.cli.view import recording_summary, recording_title
    from hexgait.viewer.server import ViewerServer

    walk = read_recording(recording_file)
    frames = walk_frames(walk)
    server = ViewerServer(walk.robot, walk.settings.terrain, recording_title(walk), port=0)
    server.show(frames, summary=recording_summary(walk))
    manager, context, page = _open(playwright, server.url, tmp_path)
    try:
        before = _settled_canvas(page)
        _assert_a_picture(before)
        page.wait_for_timeout(500)
        still = np.abs(_canvas(page) - before).mean()  # paused: the picture holds
        _scrub(page, 0.8)
        after = _canvas(page)
        assert server.time > frames.t[0] + 0.5 * (frames.t[-1] - frames.t[0])  # the server followed the slider
        moved = np.abs(after - before).mean()
        assert moved > 10 * still + 0.05, (moved, still)  # the legs moved
        screenshot = os.environ.get("HEXGAIT_VIEWER_SCREENSHOT")
        if screenshot:
            page.screenshot(path=screenshot)
    finally:
        context.close()
        manager.stop()
        server.close()


def test_the_shared_page_in_a_browser_without_a_server(recording_file, tmp_path):
    playwright = _browser()
    page_file = tmp_path / "walk.html"
    assert hexgait("view", str(recording_file), "--html", str(page_file)).returncode == 0
    manager, context, page = _open(playwright, page_file.as_uri(), tmp_path)
    try:
        _scrub(page, 0.1)  # scrubbing pauses the player
        before = _settled_canvas(page)
        _assert_a_picture(before)
        page.wait_for_timeout(500)
        still = np.abs(_canvas(page) - before).mean()
        _scrub(page, 0.9)
        moved = np.abs(_canvas(page) - before).mean()
        assert moved > 10 * still + 0.05, (moved, still)
        assert page.locator("#hexgait-torque").is_visible()
    finally:
        context.close()
        manager.stop()
