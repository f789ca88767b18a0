"""End-to-end tests of `hexgait walk` and `hexgait model`."""

import json
import os
import subprocess
import sys

import mujoco
import numpy as np
import pytest

from hexgait.recording import load_recording

FAST = ["--servo", "mx106", "--duration", "1", "--settle-time", "0.5"]  # a short walk on the cheaper servo model


def hexgait(*args, timeout=300):
    return subprocess.run([sys.executable, "-m", "hexgait", *args], capture_output=True, text=True, timeout=timeout)


def test_walk_json_is_one_object_of_every_metric():
    result = hexgait("walk", *FAST, "--json")
    assert result.returncode == 0, result.stderr
    metrics = json.loads(result.stdout)
    expected = {
        "sum_rms_power_w",
        "energy_j",
        "positive_work_j",
        "electrical_energy_j",
        "cost_of_transport",
        "electrical_cost_of_transport",
        "distance_m",
        "lateral_deviation_m",
        "heading_change_deg",
        "mean_speed_mps",
        "commanded_distance_m",
        "progress",
        "heading_error_deg",
        "roll_range_deg",
        "pitch_range_deg",
        "peak_torque_nm",
        "torque_saturation_fraction",
        "min_stability_margin_m",
        "fell",
        "slipped",
        "collisions",
        "sim_time_s",
        "physics_steps",
        "wall_time_s",
        "real_time_factor",
    }
    assert expected <= set(metrics)
    assert metrics["sim_time_s"] == pytest.approx(1.5)
    assert metrics["physics_steps"] == 600  # 1.5 s at the mx106 default of 2.5 ms


def test_walk_prints_a_readable_summary_and_records_the_time_series(tmp_path):
    path = tmp_path / "walk.npz"
    result = hexgait("walk", *FAST, "--gait", "tripod", "--record", str(path))
    assert result.returncode == 0, result.stderr
    assert "sum of RMS motor powers" in result.stdout and "distance" in result.stdout
    recording, meta = load_recording(path)
    assert recording.tau.shape == recording.omega.shape == (400, 24)  # 1 s at 2.5 ms
    np.testing.assert_allclose(recording.power, recording.tau * recording.omega)
    assert meta["settings"]["gait"] == "tripod" and meta["settings"]["servo"] == "mx106"
    assert meta["metrics"]["physics_steps"] == 600
    assert np.diff(recording.t) == pytest.approx(0.0025)


def test_model_export_loads_in_plain_mujoco(tmp_path):
    path = tmp_path / "scene.xml"
    result = hexgait("model", "--terrain", "rough:0.05:2", "--export", str(path))
    assert result.returncode == 0, result.stderr
    model = mujoco.MjModel.from_xml_path(str(path))
    assert model.nu == 24 and model.nhfield == 1
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("stand").id)
    start = data.qpos[2]
    mujoco.mj_step(model, data, nstep=500)  # a second of standing on the rough ground
    assert np.all(np.isfinite(data.qpos))
    assert abs(data.qpos[2] - start) < 0.02  # it stands: neither sinks nor jumps
    assert not any(w.number for w in data.warning)


@pytest.mark.parametrize("terrain", ["rocks:0.05:0.3:2", "blocks:0.03:0.2:2", "curb:0.1", "stairs:0.06:0.25"])
def test_walk_runs_a_cycle_on_each_new_terrain(terrain):
    result = hexgait("walk", "--terrain", terrain, "--cycles", "1", "--json")
    assert result.returncode == 0, result.stderr
    metrics = json.loads(result.stdout)
    assert not metrics["fell"] and metrics["sim_time_s"] == pytest.approx(7.0)  # 1 s settling and a 6 s cycle


def test_a_model_of_boxes_exports_and_stands_in_plain_mujoco(tmp_path):
    path = tmp_path / "scene.xml"
    result = hexgait("model", "--terrain", "blocks:0.03:0.2:1", "--export", str(path))
    assert result.returncode == 0, result.stderr
    model = mujoco.MjModel.from_xml_path(str(path))
    boxes = [model.geom(k).name for k in range(model.ngeom) if model.geom(k).name.startswith("ground_box_")]
    assert len(boxes) == 400
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("stand").id)
    start = data.qpos[2]
    mujoco.mj_step(model, data, nstep=round(2.0 / model.opt.timestep))  # two seconds of standing on the blocks
    # Set down above the highest block under each foot, it sinks onto the lower ones: by less than their 30 mm range.
    assert abs(data.qpos[2] - start) < 0.03 and not any(w.number for w in data.warning)


def test_walk_renders_a_video_with_frames(tmp_path):
    path = tmp_path / "walk.mp4"
    result = hexgait("walk", *FAST, "--video", str(path))
    if result.returncode != 0 and "cannot render" in result.stderr and not os.environ.get("CI"):
        pytest.skip(f"no off-screen GL on this machine: {result.stderr.strip()}")  # CI installs one and must pass
    assert result.returncode == 0, result.stderr
    import imageio.v2 as imageio

    reader = imageio.get_reader(path)
    frames = [frame for frame in reader]
    assert len(frames) == 30  # 1 s at 30 frames per second
    assert frames[0].shape == (480, 640, 3)
    assert frames[0].std() > 10  # a picture, not a blank


@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        (["walk", "--terrain", "lava"], "terrain 'lava' is not valid"),
        (["walk", "--friction", "-1"], "--friction = '-1': must be a number in (0, 10]"),
        (["walk", "--body-height", "0.4"], "out of reach"),
        (["walk", "--servo", "mx106", "--timestep", "0.003"], "must be a whole number of steps"),
        (["walk", "--timestep", "0.01"], "off by 10 % or more above 0.0025 s"),
        (["walk", "--servo", "robotis"], "invalid choice: 'robotis'"),
        (["walk", "--duration", "0"], "--duration = '0': must be a number in (0, ∞) s"),
        (["walk", "--cycles", "2", "--duration", "3"], "give cycles or duration, not both"),
    ],
)
def test_walk_refuses_bad_input_in_one_line(args, fragment):
    result = hexgait(*args)
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and fragment in lines[0], result.stderr


def test_missing_gl_names_the_packages_to_install_before_simulating():
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    env["MUJOCO_GL"] = "glfw"  # GLFW needs a display: without one there is no GL
    result = subprocess.run(
        [sys.executable, "-m", "hexgait", "walk", "--video", "x.mp4"],
        capture_output=True,
        text=True,
        env=env,
        timeout=120,
    )
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: cannot render") and "apt-get install libegl1" in lines[0]
    assert result.stdout == ""  # refused before any physics ran
