"""The gait on a servo bus, end to end through ROBOTIS's official SDK against the bus emulator."""

import signal
import subprocess
import sys
import time

import numpy as np
import pytest

pytest.importorskip("dynamixel_sdk")

from hexgait.gait import GaitGenerator, GaitParameters
from hexgait.hardware.bus import BusError, ServoBus
from hexgait.hardware.emulator import BusEmulator, Faults
from hexgait.hardware.mapping import ServoMap, TargetRefused
from hexgait.hardware.walker import MissingServos, run_hardware_walk

FAST_HOMING = 4.0  # rad/s: the emulated legs need not be spared


def _eventually(predicate, within=2.0):
    """The emulator works in its own thread: give it a moment to act on the last packets."""
    deadline = time.monotonic() + within
    while not predicate() and time.monotonic() < deadline:
        time.sleep(0.01)
    return predicate()


def _ids(robot):
    return [i for leg in robot.legs for i in leg.servo_ids]


def _expected_ticks(robot, gait, cycles=1):
    generator = GaitGenerator(robot, gait)
    q = np.array([generator.step().q.ravel() for _ in range(cycles * gait.ticks_per_cycle)])
    return ServoMap.from_robot(robot).to_ticks(q)


@pytest.mark.parametrize(
    ("protocol", "gait"),
    [(1, GaitParameters()), (2, GaitParameters(cycle_time=1.2, velocity=(0.04, 0.0)))],
)
def test_a_wave_cycle_sends_the_kinematics_targets_at_20_hz(robot, protocol, gait):
    with BusEmulator(_ids(robot), protocol) as emulator:
        bus = ServoBus(emulator.device, protocol)
        log = run_hardware_walk(robot, gait, bus, homing_speed=FAST_HOMING)
        bus.close()
        writes = emulator.goal_log
    expected = _expected_ticks(robot, gait)
    assert log.stop_reason == "finished" and len(log.t) == len(expected)
    walk = writes[-len(expected) :]  # after the homing moves
    ids = _ids(robot)
    sent = np.array([[goals[i] for i in ids] for _, goals in walk])
    assert np.abs(sent - expected).max() <= 1  # every tick, all 24 goal positions
    arrivals = np.array([t for t, _ in walk])
    rate = (len(arrivals) - 1) / (arrivals[-1] - arrivals[0])
    assert rate == pytest.approx(20.0, rel=0.10)
    # the state read back follows the targets (the emulated shafts move at up to 45 rpm)
    final = log.q[-1]
    np.testing.assert_allclose(final, log.q_target[-1], atol=0.2)


def test_a_missing_servo_stops_the_start_and_nothing_moves(robot):
    with BusEmulator(_ids(robot), 1, Faults(missing={7})) as emulator:
        bus = ServoBus(emulator.device, 1, retries=1)
        with pytest.raises(MissingServos, match=r"servos \[7\] do not answer \(LM_tibia\); found \[1, 2, .*expected"):
            run_hardware_walk(robot, GaitParameters(), bus, homing_speed=FAST_HOMING)
        bus.close()
        assert emulator.goal_log == []
        assert all(s.get("torque_enable") == 0 for s in emulator.servos.values())


@pytest.mark.parametrize("on_exit", ["hold", "release"])
def test_corrupted_packets_stop_the_walk_in_the_configured_safe_state(robot, on_exit):
    # From 1 s on (the walk is under way) every status packet arrives with a bad checksum, as on a damaged cable.
    with BusEmulator(_ids(robot), 1, Faults(corrupt_after=1.0)) as emulator:
        bus = ServoBus(emulator.device, 1)
        with pytest.raises(
            BusError,
            match=r"state failed 3 times \(\[TxRxResult\] Incorrect status packet!\).*gait was stopped",
        ):
            run_hardware_walk(robot, GaitParameters(), bus, on_exit=on_exit, homing_speed=FAST_HOMING)
        bus.close()
        wanted = 1 if on_exit == "hold" else 0
        assert _eventually(lambda: all(s.get("torque_enable") == wanted for s in emulator.servos.values()))


def test_a_silent_bus_stops_the_walk_and_releases_as_configured(robot):
    with BusEmulator(_ids(robot), 2, Faults(silent_after=1.0)) as emulator:
        bus = ServoBus(emulator.device, 2)
        started = time.monotonic()
        with pytest.raises(BusError, match=r"no valid answer from servos \[1, 2, .*released \(torque off\)"):
            run_hardware_walk(robot, GaitParameters(), bus, on_exit="release", homing_speed=FAST_HOMING)
        bus.close()
        assert time.monotonic() - started < 5.0  # bounded retries, not a hang
        assert _eventually(lambda: all(s.get("torque_enable") == 0 for s in emulator.servos.values()))


def test_a_servo_alarm_is_reported_and_stops_the_walk(robot):
    with BusEmulator(_ids(robot), 2, Faults(overload={3: 0.5})) as emulator:
        bus = ServoBus(emulator.device, 2)
        with pytest.raises(BusError, match=r"servo alarm: 3 \(LF_tibia\): overload"):
            run_hardware_walk(robot, GaitParameters(), bus, homing_speed=FAST_HOMING)
        bus.close()


def test_targets_outside_the_tick_limits_are_refused_before_anything_is_sent(robot, tmp_path):
    import hexgait

    text = (
        hexgait.default_robot_path()
        .read_text()
        .replace(
            "tick_limits = [[0, 4095], [0, 4095], [0, 4095], [0, 4095]]",
            "tick_limits = [[0, 4095], [1500, 2600], [0, 4095], [0, 4095]]",
        )
    )
    path = tmp_path / "narrow.toml"
    path.write_text(text)
    narrow = hexgait.load_robot(path)
    with BusEmulator(_ids(narrow), 1) as emulator:
        bus = ServoBus(emulator.device, 1)
        with pytest.raises(
            TargetRefused, match=r"joint LF_femur \(servo 2\): target .* outside its limits \[1500, 2600\]"
        ):
            run_hardware_walk(narrow, GaitParameters(), bus)
        bus.close()
        assert emulator.goal_log == []


def test_the_mapping_round_trips_and_honours_directions(robot):
    servos = ServoMap.from_robot(robot)
    q = np.linspace(-1.0, 1.0, 24)
    np.testing.assert_allclose(servos.to_angles(servos.to_ticks(q)), q, atol=np.pi / 4096)
    flipped = ServoMap(servos.ids, -servos.directions, servos.zero_ticks, servos.tick_limits)
    np.testing.assert_array_equal(flipped.to_ticks(q) - 2048, -(servos.to_ticks(q) - 2048))


def test_ctrl_c_stops_the_walk_smoothly_from_the_command_line(tmp_path):
    emulator = subprocess.Popen(
        [sys.executable, "-m", "hexgait", "hw", "emulate"], stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True
    )
    try:
        device = emulator.stdout.readline().strip()
        assert device.startswith("/dev/")
        scan = subprocess.run(
            [sys.executable, "-m", "hexgait", "hw", "scan", "--port", device, "--ids", "1:24", "--json"],
            capture_output=True,
            text=True,
            timeout=60,
        )
        assert scan.returncode == 0, scan.stderr
        import json

        assert [s["id"] for s in json.loads(scan.stdout)] == list(range(1, 25))
        walker = subprocess.Popen(
            [
                sys.executable,
                "-m",
                "hexgait",
                "hw",
                "walk",
                "--port",
                device,
                "--homing-speed",
                "4",
                "--cycles",
                "3",
                "--record",
                str(tmp_path / "hw.npz"),
            ],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        time.sleep(4.0)
        walker.send_signal(signal.SIGINT)
        out, err = walker.communicate(timeout=30)
        assert walker.returncode == 0, err
        assert "stopped: signal; servos hold" in out
        log = np.load(tmp_path / "hw.npz")
        assert 0 < len(log["t"]) < 360 and log["q"].shape[1] == 24
    finally:
        emulator.send_signal(signal.SIGINT)
        emulator.wait(timeout=10)
