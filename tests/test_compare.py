"""`hexgait compare`: two recordings of the same gait, tick by tick. A run against itself differs by nothing; a
hardware log made from a simulation with a known zero offset, torque gain and lateness gives them back."""

import json
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from hexgait.compare import compare, tick_samples
from hexgait.description import JOINTS
from hexgait.recording import Recording, save_recording
from hexgait.replay import read_recording
from hexgait.scenario import effective_parameters, walk_settings
from hexgait.walk import simulate_walk

GAIT = {"servo": "mx106", "cycle_time": 1.2, "speed": 0.04, "settle_time": 0.5}
OFFSET_JOINT, OFFSET = JOINTS.index("RM_femur"), np.radians(2.0)
GAIN, LATE = 1.3, 0.004  # s


@pytest.fixture(scope="module")
def simulated(robot, tmp_path_factory):
    folder = tmp_path_factory.mktemp("compare")
    result = simulate_walk(robot, walk_settings(GAIT))
    path = folder / "sim.npz"
    save_recording(result.recording, path, robot, {"settings": effective_parameters(GAIT)})
    return path, result.recording


def _hardware_log(recording: Recording, robot, path: Path) -> Path:
    """What the hardware walker would have logged had the robot been the simulation with the femur RM 2° off zero,
    torques read 30 % high, every tick sent 4 ms late and the state read every other tick."""
    s = tick_samples(recording)
    q, tau, omega = s.q.copy(), GAIN * s.tau, s.omega.copy()
    q[:, OFFSET_JOINT] += OFFSET
    for values in (q, tau, omega):
        values[1::2] = np.nan
    log = Recording(
        source="hardware",
        dt=1.0 / recording.rate,
        rate=recording.rate,
        t=s.tick / recording.rate + LATE,
        q_target=s.q_target,
        contact_planned=np.zeros((len(s.tick), 6), dtype=bool),
        q=q,
        omega=omega,
        tau=tau,
        power=tau * omega,
    )
    save_recording(log, path, robot, {"settings": {k: v for k, v in GAIT.items() if k != "servo"}})
    return path


def test_a_run_against_itself_differs_by_nothing(simulated):
    path, _ = simulated
    walk = read_recording(path)
    report = compare(walk, walk)
    assert report["targets_max_difference_deg"] == 0.0
    assert all(v["rms_deg"] == 0.0 for v in report["joint_difference"].values())
    assert all(v["gain_b_over_a"] == pytest.approx(1.0) for v in report["torque"].values())
    assert all(v == 0.0 for v in report["zero_offsets_deg"].values())
    assert report["tick_timing"]["a"]["max_lateness_ms"] == pytest.approx(0.0, abs=1e-9)


def test_a_zero_offset_a_torque_gain_and_late_ticks_are_found(simulated, robot, tmp_path):
    path, recording = simulated
    report = compare(read_recording(path), read_recording(_hardware_log(recording, robot, tmp_path / "hw.npz")))
    offsets = report["zero_offsets_deg"]
    assert offsets["RM_femur"] == pytest.approx(2.0)
    assert max(abs(v) for name, v in offsets.items() if name != "RM_femur") < 1e-9
    assert all(v["gain_b_over_a"] == pytest.approx(GAIN) for v in report["torque"].values())
    assert report["tick_timing"]["b"]["max_lateness_ms"] == pytest.approx(LATE * 1000)
    assert report["ticks_read_by_both"] == (report["common_ticks"] + 1) // 2
    assert report["metrics"]["peak_torque_nm"]["b_over_a"] == pytest.approx(GAIN)


def test_a_simulation_is_sampled_as_the_walker_samples(simulated):
    _, recording = simulated
    s = tick_samples(recording)
    steps = recording.steps_per_tick
    first = round(recording.t[0] / recording.dt)  # physics steps since the gait started
    k = s.tick[3]
    assert np.array_equal(s.q[3], recording.q[k * steps - first])  # the state at the tick's moment
    assert np.array_equal(s.q_target[3], recording.q_target[(k + 1) * steps - first])  # the target held after it


def test_a_simulation_is_compared_at_the_moment_the_hardware_read(simulated, robot, tmp_path):
    # an open loop reads its state a few milliseconds after its goals left: the simulation is sampled as late
    path, recording = simulated
    lag = 2 * recording.dt
    s = tick_samples(recording, lag)
    first, steps, k = round(recording.t[0] / recording.dt), recording.steps_per_tick, s.tick[3]
    assert np.array_equal(s.q[3], recording.q[k * steps + 2 - first])
    moment = s.tick / recording.rate
    log = Recording(
        source="hardware",
        dt=1.0 / recording.rate,
        rate=recording.rate,
        t=moment,
        t_read=moment + lag,
        q_target=s.q_target,
        contact_planned=np.zeros((len(s.tick), 6), dtype=bool),
        q=s.q,
        omega=s.omega,
        tau=s.tau,
        power=s.tau * s.omega,
    )
    settings = {"settings": {k: v for k, v in GAIT.items() if k != "servo"}}
    save_recording(log, tmp_path / "read.npz", robot, settings)
    save_recording(replace(log, t_read=None), tmp_path / "untimed.npz", robot, settings)
    timed = compare(read_recording(path), read_recording(tmp_path / "read.npz"))
    assert timed["read_lag_ms"] == {"a": 0.0, "b": pytest.approx(lag * 1000)}
    assert timed["metrics"]["sum_rms_power_w"]["b_over_a"] == pytest.approx(1.0)
    assert all(v["rms_deg"] == 0.0 for v in timed["joint_difference"].values())
    untimed = compare(read_recording(path), read_recording(tmp_path / "untimed.npz"))  # read at the tick's moment
    assert untimed["read_lag_ms"]["b"] == 0.0
    assert untimed["metrics"]["sum_rms_power_w"]["b_over_a"] > 1.1  # the servos already answering the new goals


def _hexgait(*args, cwd):
    return subprocess.run([sys.executable, "-m", "hexgait", *args], capture_output=True, text=True, cwd=cwd)


def test_compare_prints_json_and_writes_its_figure(simulated, robot, tmp_path):
    path, recording = simulated
    log = _hardware_log(recording, robot, tmp_path / "hw.npz")
    result = _hexgait("compare", str(path), str(log), "--json", "--plot", "c.png", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    report = json.loads(result.stdout)
    assert report["a"]["source"] == "simulation" and report["b"]["source"] == "hardware"
    assert (tmp_path / "c.png").stat().st_size > 10_000


def test_two_different_gaits_are_refused_on_one_line(simulated, robot, tmp_path):
    path, recording = simulated
    other = tmp_path / "other.npz"
    save_recording(replace(recording), other, robot, {"settings": {**GAIT, "speed": 0.02}})
    result = _hexgait("compare", str(path), str(other), cwd=tmp_path)
    assert result.returncode == 2
    assert result.stderr.count("\n") == 1 and "not the same gait" in result.stderr and "speed" in result.stderr
