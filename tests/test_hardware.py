"""The gait on a servo bus, end to end through ROBOTIS's official SDK against the bus emulator."""

import dataclasses

import numpy as np
import pytest

pytest.importorskip("dynamixel_sdk")

from emulated_bus import FAST_HOMING, servo_ids
from hexgait.errors import HexgaitError
from hexgait.gait import GaitGenerator, GaitParameters
from hexgait.hardware.backend import MissingServos
from hexgait.hardware.bus import BusError, ServoBus, ServoConfigurationError
from hexgait.hardware.control_table import Item
from hexgait.hardware.emulator import BusEmulator, Faults
from hexgait.hardware.mapping import ServoMap, TargetRefused
from hexgait.hardware.walker import run_hardware_walk

pytestmark = pytest.mark.usefixtures("prompt_emulator")

CALM = 0.5  # s a tick may be late: the deadline is tested in test_failsafe.py, not a busy test machine's hiccups


def _expected_ticks(robot, gait, cycles=1):
    generator = GaitGenerator(robot, gait)
    q = np.array([generator.step().q.ravel() for _ in range(cycles * gait.ticks_per_cycle)])
    return ServoMap.from_robot(robot).to_ticks(q)


@pytest.mark.parametrize(
    ("protocol", "gait"),
    [(1, GaitParameters()), (2, GaitParameters(cycle_time=1.2, velocity=(0.04, 0.0)))],
)
def test_a_wave_cycle_sends_the_kinematics_targets_at_20_hz(robot, protocol, gait):
    with BusEmulator(servo_ids(robot), protocol) as emulator:
        bus = ServoBus(emulator.device, protocol)
        said = []
        log = run_hardware_walk(robot, gait, bus, homing_speed=FAST_HOMING, progress=said.append, late_budget=CALM)
        bus.close()
        writes = emulator.goal_log
        delays = {s.get("return_delay_time") for s in emulator.servos.values()}
    expected = _expected_ticks(robot, gait)
    assert log.stop_reason == "finished" and len(log.t) == len(expected)
    assert log.safe_state == "servos hold their last goals (torque on, verified on all 24)"
    # the factory 500 µs Return Delay Time is set to 0 before the torque goes on, and the user told
    assert delays == {0} and "Return Delay Time set to 0 on 24 servo(s) (it was up to 500 µs)" in said
    walk = writes[-len(expected) :]  # after the homing moves
    ids = servo_ids(robot)
    sent = np.array([[goals[i] for i in ids] for _, goals in walk])
    assert np.abs(sent - expected).max() <= 1  # every tick, all 24 goal positions
    arrivals = np.array([t for t, _ in walk])
    rate = (len(arrivals) - 1) / (arrivals[-1] - arrivals[0])
    assert rate == pytest.approx(20.0, rel=0.10)
    # an open loop reads each tick's state after its goals left, and logs when it asked
    read = np.isfinite(log.t_read)
    assert read.any() and np.array_equal(read, np.isfinite(log.q[:, 0])) and np.all(log.t_read[read] >= log.t[read])
    # the state read back follows the targets (the emulated shafts move at up to 45 rpm)
    final = log.q[-1]
    np.testing.assert_allclose(final, log.q_target[-1], atol=0.2)


def test_a_missing_servo_stops_the_start_and_nothing_moves(robot):
    with BusEmulator(servo_ids(robot), 1, Faults(missing={7})) as emulator:
        bus = ServoBus(emulator.device, 1, retries=1)
        with pytest.raises(MissingServos, match=r"servos \[7\] do not answer \(LM_tibia\); found \[1, 2, .*expected"):
            run_hardware_walk(robot, GaitParameters(), bus, homing_speed=FAST_HOMING)
        assert emulator.goal_log == []
        assert set(bus.torque(servo_ids(robot)).values()) == {False}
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
    with BusEmulator(servo_ids(narrow), 1) as emulator:
        bus = ServoBus(emulator.device, 1)
        with pytest.raises(
            TargetRefused, match=r"joint LF_femur \(servo 2\): target .* outside its limits \[1500, 2600\]"
        ):
            run_hardware_walk(narrow, GaitParameters(), bus)
        bus.close()
        assert emulator.goal_log == []


def test_a_leg_resting_outside_its_joint_limits_is_refused_before_anything_moves(robot, tmp_path):
    import hexgait

    # every coxa's zero 1138 ticks (100°) below the emulator's resting 2048: each coxa reads +100°, past its 70°
    text = (
        hexgait.default_robot_path()
        .read_text()
        .replace("zero_ticks = [2048, 2048, 2048, 2048]", "zero_ticks = [910, 2048, 2048, 2048]")
    )
    path = tmp_path / "turned.toml"
    path.write_text(text)
    turned = hexgait.load_robot(path)
    with BusEmulator(servo_ids(turned), 1) as emulator:
        bus = ServoBus(emulator.device, 1)
        with pytest.raises(
            HexgaitError, match=r"^servo 1 \(LF_coxa\) is at 100\.0°, outside its joint limits \[-70, 70\]°"
        ):
            run_hardware_walk(turned, GaitParameters(), bus)
        bus.close()
        assert emulator.goal_log == []


def test_the_mapping_round_trips_and_honours_directions(robot):
    servos = ServoMap.from_robot(robot)
    q = np.linspace(-1.0, 1.0, 24)
    np.testing.assert_allclose(servos.to_angles(servos.to_ticks(q)), q, atol=np.pi / 4096)
    flipped = dataclasses.replace(servos, directions=-servos.directions)
    np.testing.assert_array_equal(flipped.to_ticks(q) - 2048, -(servos.to_ticks(q) - 2048))


@pytest.mark.parametrize("past", ["above", "below", "nan", "inf"])
def test_a_target_outside_its_joint_limits_or_not_a_number_is_refused_not_clamped(robot, past):
    servos = ServoMap.from_robot(robot)
    stance = GaitGenerator(robot, GaitParameters()).standing_stance().q.reshape(24)
    np.testing.assert_array_equal(servos.targets(stance), servos.to_ticks(stance))
    joint = 5  # LM femur
    low, high = servos.joint_limits[joint]
    q = stance.copy()
    q[joint] = {"above": high + 0.01, "below": low - 0.01, "nan": np.nan, "inf": np.inf}[past]
    servos.to_ticks(np.nan_to_num(q, posinf=high + 0.01))  # within the servo's tick limits: the joint's refuse it
    with pytest.raises(TargetRefused, match=r"^joint LM_femur \(servo 6\): target .* outside its joint limits"):
        servos.targets(q)


# --- the bus against the firmware's rules ---------------------------------------------------------------------------


def _untouched(emulator):
    """Nothing was moved: no goal sent, every torque off."""
    return emulator.goal_log == [] and all(s.get("torque_enable") == 0 for s in emulator.servos.values())


@pytest.mark.parametrize(("protocol", "address", "error"), [(1, 60, 0x08), (2, 400, 0x07)])
def test_a_refused_read_raises_instead_of_returning_a_junk_value(protocol, address, error):
    with BusEmulator(list(range(1, 5)), protocol) as emulator:
        bus = ServoBus(emulator.device, protocol, retries=2)
        # a reserved address: the servo answers with its range (1.0) or access (2.0) error, and no data
        nowhere = Item("nowhere", address, 2, "R", 0, 0, 9, False)
        bus.table = dataclasses.replace(bus.table, items=(*bus.table.items, nowhere))
        with pytest.raises(
            BusError, match=rf"reading nowhere of servo 2 failed 2 times: refused with status error 0x0{error}"
        ):
            bus.read(2, "nowhere")
        bus.close()


@pytest.mark.parametrize("protocol", [1, 2])
def test_alarm_bits_are_alarms_not_refusals(protocol):
    with BusEmulator(list(range(1, 5)), protocol, Faults(overload={3: 0.0})) as emulator:
        bus = ServoBus(emulator.device, protocol)
        assert bus.read(3, "present_position") == 2048  # the overload bit rides on a valid answer
        state = bus.read_state([1, 2, 3, 4])
        bus.close()
    assert state.alarms == {3: ["overload"]} and list(state.position) == [2048] * 4


def _limited(emulator, servo_id, low, high):
    servo = emulator.servos[servo_id]
    names = (
        ("cw_angle_limit", "ccw_angle_limit")
        if emulator.protocol == 1
        else ("min_position_limit", "max_position_limit")
    )
    servo.set(names[0], low)
    servo.set(names[1], high)


@pytest.mark.parametrize(("protocol", "source"), [(1, "CW/CCW Angle Limit"), (2, "Min/Max Position Limit")])
def test_firmware_limits_narrower_than_the_description_are_refused_before_anything_moves(robot, protocol, source):
    # the servo would drop a goal outside its own limits, silently under a Sync Write
    with BusEmulator(servo_ids(robot), protocol) as emulator:
        _limited(emulator, 2, 1000, 3000)
        bus = ServoBus(emulator.device, protocol)
        with pytest.raises(
            ServoConfigurationError,
            match=rf"servo 2 \(LF_femur\): the robot description's tick_limits \[0, 4095\] are wider than the "
            rf"firmware's {source} \[1000, 3000\].*nothing was moved",
        ):
            run_hardware_walk(robot, GaitParameters(), bus)
        bus.close()
        assert _untouched(emulator)


@pytest.mark.parametrize(("protocol", "mode"), [(1, "Wheel Mode"), (2, "Velocity Control Mode")])
def test_a_servo_in_a_mode_that_ignores_goal_position_is_refused(robot, protocol, mode):
    with BusEmulator(servo_ids(robot), protocol) as emulator:
        if protocol == 1:
            _limited(emulator, 9, 0, 0)
        else:
            emulator.servos[9].set("operating_mode", 1)
        bus = ServoBus(emulator.device, protocol)
        with pytest.raises(ServoConfigurationError, match=rf"servo 9 \(LR_coxa\) is in {mode}.*ignores Goal Position"):
            run_hardware_walk(robot, GaitParameters(), bus)
        bus.close()
        assert _untouched(emulator)


@pytest.mark.parametrize("protocol", [1, 2])
def test_status_return_level_0_is_refused_with_an_explanation(robot, protocol):
    # level 0 answers Ping only: the reads, Sync Read and Bulk Read the walk lives on would all time out
    with BusEmulator(servo_ids(robot), protocol) as emulator:
        emulator.servos[5].set("status_return_level", 0)
        bus = ServoBus(emulator.device, protocol, retries=2)
        with pytest.raises(
            ServoConfigurationError, match=r"servo 5 answers Ping but not Read: its Status Return Level .* is 0"
        ):
            run_hardware_walk(robot, GaitParameters(), bus)
        bus.close()
        assert _untouched(emulator)


@pytest.mark.parametrize("position", [-28672, -1, 0, 2048, 28672])
def test_a_state_read_decodes_present_position_as_the_control_table_does(position):
    # Protocol 1.0's Present Position is signed in multi-turn mode: the state block and a single Read agree
    from hexgait.hardware.firmware import Firmware1

    item = Firmware1.table.field("present_position")
    block = item.encode(position) + bytes(Firmware1.table.state_block[1] - item.size)
    assert Firmware1().decode_state(block).position == item.decode(item.encode(position)) == position
