"""The bus emulator against ROBOTIS's e-Manual, through the official SDK: the packets of the Protocol 1.0 and 2.0
pages byte for byte, the MX-106 control tables, and each refusal with its error code."""

import itertools
import subprocess
import sys
import time

import pytest

pytest.importorskip("dynamixel_sdk")

from dynamixel_sdk import COMM_SUCCESS, PacketHandler, PortHandler

from hexgait.errors import HexgaitError
from hexgait.hardware.control_table import TABLES
from hexgait.hardware.emulator import BusEmulator, Faults
from hexgait.hardware.protocol import encode


def h(text):
    return bytes.fromhex(text)


class Wire:
    """The SDK's port on an emulator: raw packets out, raw bytes back."""

    def __init__(self, emulator, protocol):
        self.emulator = emulator
        self.port = PortHandler(emulator.device)
        assert self.port.openPort() and self.port.setBaudRate(1_000_000)
        self.sdk = PacketHandler(float(protocol))
        self.protocol = protocol

    def send(self, raw, expect, within=2.0):
        """Write ``raw`` and read until ``expect`` bytes came back (or ``within`` s passed)."""
        self.port.clearPort()
        self.port.writePort(raw)
        received = b""
        deadline = time.monotonic() + within
        while len(received) < expect and time.monotonic() < deadline:
            received += self.port.readPort(expect - len(received))
        return received

    def ping_status(self, servo_id=1):
        if self.protocol == 1:
            return encode(1, servo_id, 0, status=True)
        servo = self.servo(servo_id)
        params = servo.get("model_number").to_bytes(2, "little") + bytes([servo.get("firmware")])
        return encode(2, servo_id, 0, params, status=True)

    def then_ping(self, raw, servo_id=1):
        """Send ``raw`` then a Ping: everything that comes back before the Ping's own status (empty when ``raw``
        got no answer)."""
        ping = encode(self.protocol, servo_id, 0x01)
        expected = self.ping_status(servo_id)
        received = self.send(raw + ping, 4096, within=0.5)
        assert received.endswith(expected), received.hex(" ")
        return received[: -len(expected)]

    def servo(self, servo_id):
        return next(s for s in self.emulator.servos.values() if s.id == servo_id)

    def status(self, error=0, params=b"", servo_id=1):
        return encode(self.protocol, servo_id, error, params, status=True)

    def read(self, name, servo_id=1):
        item = TABLES[self.protocol].field(name)
        reader = {1: self.sdk.read1ByteTxRx, 2: self.sdk.read2ByteTxRx, 4: self.sdk.read4ByteTxRx}[item.size]
        value, result, error = reader(self.port, servo_id, item.address)
        assert result == COMM_SUCCESS and error == 0, self.sdk.getTxRxResult(result)
        return item.decode(int(value).to_bytes(item.size, "little"))

    def write(self, name, value, servo_id=1):
        """An SDK Write; the status error byte."""
        item = TABLES[self.protocol].field(name)
        data = list(item.encode(value))
        result, error = self.sdk.writeTxRx(self.port, servo_id, item.address, item.size, data)
        assert result == COMM_SUCCESS, self.sdk.getTxRxResult(result)
        return error

    def instruction(self, code, params=b"", servo_id=1):
        return encode(self.protocol, servo_id, code, params)


@pytest.fixture
def bus(request):
    protocol, ids = request.param if isinstance(request.param, tuple) else (request.param, [1, 2])
    with BusEmulator(ids, protocol) as emulator:
        wire = Wire(emulator, protocol)
        yield wire
        wire.port.closePort()


BOTH = pytest.mark.parametrize("bus", [1, 2], indirect=True)
P1 = pytest.mark.parametrize("bus", [1], indirect=True)
P2 = pytest.mark.parametrize("bus", [2], indirect=True)


def _address(protocol, name):
    address = TABLES[protocol].field(name).address
    return address.to_bytes(1 if protocol == 1 else 2, "little")


# --- The e-Manual's example packets -------------------------------------------------------------------------------


@P1
def test_protocol_1_ping_read_and_reg_write_examples(bus):
    assert bus.send(h("FF FF 01 02 01 FB"), 6) == h("FF FF 01 02 00 FC")
    bus.servo(1).set("present_temperature", 32)
    assert bus.send(h("FF FF 01 04 02 2B 01 CC"), 7) == h("FF FF 01 03 00 20 DB")
    # Reg Write 500 to Goal Position, then a broadcast Action (no status): the goal moves only then
    assert bus.send(h("FF FF 01 05 04 1E F4 01 E2"), 6) == h("FF FF 01 02 00 FC")
    assert (bus.read("registered"), bus.read("goal_position")) == (1, 2048)
    assert bus.then_ping(h("FF FF FE 02 05 FA")) == b""
    assert (bus.read("registered"), bus.read("goal_position")) == (0, 500)
    assert bus.send(h("FF FF 01 02 05 F7"), 6) == h("FF FF 01 02 40 BC")  # Action with none left: Instruction Error


@pytest.mark.parametrize("bus", [(1, [0, 1])], indirect=True)
def test_protocol_1_sync_write_and_factory_reset_examples(bus):
    assert bus.then_ping(h("FF FF FE 0E 83 1E 04 00 10 00 50 01 01 20 02 60 03 67")) == b""
    assert [bus.read(name, 0) for name in ("goal_position", "moving_speed")] == [0x010, 0x150]
    assert [bus.read(name, 1) for name in ("goal_position", "moving_speed")] == [0x220, 0x360]
    assert bus.write("return_delay_time", 0, servo_id=0) == 0
    assert bus.send(h("FF FF 00 02 06 F7"), 6) == h("FF FF 00 02 00 FD")  # answered as ID 0, the ID it was sent to
    reset = bus.emulator.servos[0]
    assert (reset.get("return_delay_time"), reset.id) == (250, 1)  # the factory values, the ID included


@pytest.mark.parametrize("bus", [(1, [5, 6])], indirect=True)
def test_protocol_1_broadcast_write_example(bus):
    silent = bus.send(h("FF FF FE 04 03 03 01 F6"), 64, within=0.3)  # ID 1 to every servo: none answers
    assert silent == b"" and [servo.id for servo in bus.emulator.servos.values()] == [1, 1]


@P1
def test_protocol_1_bulk_read_example(bus):
    bus.servo(1).set("goal_position", 0x0123)
    bus.servo(2).position = 0x0800
    received = bus.send(h("FF FF FE 09 92 00 02 01 1E 02 02 24 1D"), 16)
    assert received == h("FF FF 01 04 00 23 01 D6") + h("FF FF 02 04 00 00 08 F1")


@P2
def test_protocol_2_ping_read_write_and_sync_read_examples(bus):
    for servo in bus.emulator.servos.values():  # the e-Manual's XM430-W210: model 1030, firmware 38
        servo.set("model_number", 1030)
        servo.set("firmware", 38)
    assert bus.send(h("FF FF FD 00 01 03 00 01 19 4E"), 14) == h("FF FF FD 00 01 07 00 55 00 06 04 26 65 5D")
    broadcast = bus.send(h("FF FF FD 00 FE 03 00 01 31 42"), 28)
    assert broadcast == h("FF FF FD 00 01 07 00 55 00 06 04 26 65 5D FF FF FD 00 02 07 00 55 00 06 04 26 6F 6D")
    bus.servo(1).position, bus.servo(2).position = 166, 2079
    read = bus.send(h("FF FF FD 00 01 07 00 02 84 00 04 00 1D 15"), 15)
    assert read == h("FF FF FD 00 01 08 00 55 00 A6 00 00 00 8C C0")
    sync = bus.send(h("FF FF FD 00 FE 09 00 82 84 00 04 00 01 02 CE FA"), 30)
    assert sync == h("FF FF FD 00 01 08 00 55 00 A6 00 00 00 8C C0 FF FF FD 00 02 08 00 55 00 1F 08 00 00 BA BE")
    write = bus.send(h("FF FF FD 00 01 09 00 03 74 00 00 02 00 00 CA 89"), 11)
    assert write == h("FF FF FD 00 01 04 00 55 00 A1 0C") and bus.read("goal_position") == 512


@P2
def test_protocol_2_sync_write_bulk_read_and_reg_write_examples(bus):
    sync_write = "FF FF FD 00 FE 11 00 83 74 00 04 00 01 96 00 00 00 02 AA 00 00 00 82 87"
    assert bus.then_ping(h(sync_write)) == b""
    assert (bus.read("goal_position", 1), bus.read("goal_position", 2)) == (150, 170)
    bus.servo(1).set("present_input_voltage", 119)
    bus.servo(2).set("present_temperature", 36)
    bulk = bus.send(h("FF FF FD 00 FE 0D 00 92 01 90 00 02 00 02 92 00 01 00 1A 05"), 25)
    assert bulk == h("FF FF FD 00 01 06 00 55 00 77 00 C3 69 FF FF FD 00 02 05 00 55 00 24 8B A9")
    done = h("FF FF FD 00 01 04 00 55 00 A1 0C")
    bus.write("operating_mode", 1)  # Velocity Control Mode: Goal Velocity is its goal
    assert bus.send(h("FF FF FD 00 01 09 00 04 68 00 C8 00 00 00 AE 8E"), 11) == done  # Reg Write 200
    assert (bus.read("registered_instruction"), bus.read("goal_velocity")) == (1, 0)
    assert bus.send(h("FF FF FD 00 01 03 00 05 02 CE"), 11) == done  # Action
    assert (bus.read("registered_instruction"), bus.read("goal_velocity")) == (0, 200)


@P2
def test_protocol_2_factory_reset_reboot_and_clear_examples(bus):
    done = h("FF FF FD 00 01 04 00 55 00 A1 0C")
    bus.write("return_delay_time", 10)
    assert bus.send(h("FF FF FD 00 01 04 00 06 01 A1 E6"), 11) == done  # reset all but the ID
    assert bus.read("return_delay_time") == 250
    bus.write("led", 1)
    assert bus.send(h("FF FF FD 00 01 03 00 08 2F 4E"), 11) == done  # Reboot: RAM to its power-on values
    assert bus.read("led") == 0
    assert bus.write("operating_mode", 4) == 0  # Extended Position Control Mode, three turns on
    bus.servo(1).position = 3 * 4096 + 100
    assert bus.send(h("FF FF FD 00 01 08 00 10 01 44 58 4C 22 B1 DC"), 11) == done
    assert bus.read("present_position") == 100


# --- Status Return Level, broadcast, Return Delay Time --------------------------------------------------------------


@BOTH
@pytest.mark.parametrize(
    ("level", "read_answered", "write_answered"), [(0, False, False), (1, True, False), (2, True, True)]
)
def test_the_status_return_level_decides_what_is_answered(bus, level, read_answered, write_answered):
    assert bus.write("status_return_level", level) == 0  # answered: the level was 2 when it arrived
    assert bus.servo(1).get("status_return_level") == level
    read = bus.instruction(0x02, _address(bus.protocol, "id") + (b"\x01" if bus.protocol == 1 else b"\x01\x00"))
    assert bus.then_ping(read) == (bus.status(params=b"\x01") if read_answered else b"")
    write = bus.instruction(0x03, _address(bus.protocol, "led") + b"\x01")
    assert bus.then_ping(write) == (bus.status() if write_answered else b"")
    assert bus.servo(1).get("led") == 1  # applied either way


@BOTH
def test_broadcast_reads_and_writes_get_no_status(bus):
    read = bus.instruction(0x02, _address(bus.protocol, "id") + (b"\x01" if bus.protocol == 1 else b"\x01\x00"), 0xFE)
    assert bus.then_ping(read) == b""
    write = bus.instruction(0x03, _address(bus.protocol, "led") + b"\x01", 0xFE)
    assert bus.then_ping(write) == b""
    assert [s.get("led") for s in bus.emulator.servos.values()] == [1, 1]


@BOTH
def test_return_delay_time_reads_its_factory_value_and_is_writable(bus):
    assert bus.read("return_delay_time") == 250  # 2 µs units: 500 µs
    assert bus.servo(1).return_delay() == pytest.approx(500e-6)
    assert bus.write("return_delay_time", 0) == 0 and bus.servo(1).return_delay() == 0


# --- Checksum and CRC errors, framing --------------------------------------------------------------------------------


@BOTH
def test_a_corrupted_instruction_is_answered_with_the_checksum_error_and_not_executed(bus):
    write = bytearray(bus.instruction(0x03, _address(bus.protocol, "led") + b"\x01"))
    write[-1] ^= 0x01
    expected = h("FF FF 01 02 10 EC") if bus.protocol == 1 else encode(2, 1, 0x03, status=True)
    assert bus.send(bytes(write), len(expected)) == expected
    assert bus.servo(1).get("led") == 0
    if bus.protocol == 2:
        assert expected == h("FF FF FD 00 01 04 00 55 03") + expected[-2:]
    bus.write("status_return_level", 1)  # a corrupted Write is then not answered either
    assert bus.then_ping(bytes(write)) == b""


@BOTH
@pytest.mark.parametrize("garbage", ["FF", "FF FF", "00 13 FF", "FF FF FD"])
def test_garbage_before_a_packet_does_not_corrupt_it(bus, garbage):
    expected = bus.ping_status()
    assert bus.send(h(garbage) + bus.instruction(0x01), len(expected)) == expected


@BOTH
def test_a_false_header_claiming_a_long_packet_is_given_up_after_a_silence(bus):
    false_header = h("FF FF 01 FF") if bus.protocol == 1 else h("FF FF FD 00 01 FF 00")
    expected = bus.ping_status()
    assert bus.send(false_header + bus.instruction(0x01), len(expected)) == expected


# --- Refused writes and reads ---------------------------------------------------------------------------------------


@P1
@pytest.mark.parametrize(
    ("name", "value", "error"),
    [
        ("status_return_level", 3, 0x08),  # out of range: Range Error
        ("present_position", 100, 0x08),  # read-only
        ("model_number", 1, 0x08),
        ("goal_position", 3500, 0x02),  # beyond CCW Angle Limit 3000: Angle Limit Error
        ("goal_position", 500, 0x02),  # below CW Angle Limit 1000
        ("moving_speed", 1500, 0x08),  # above 1,023 outside Wheel Mode
    ],
)
def test_protocol_1_refuses_bad_writes_and_applies_nothing(bus, name, value, error):
    assert bus.write("cw_angle_limit", 1000) == 0 and bus.write("ccw_angle_limit", 3000) == 0
    before = bus.servo(1).get(name)
    item = TABLES[1].field(name)
    packet = bus.instruction(0x03, bytes([item.address]) + item.encode(value))
    assert bus.send(packet, 6) == bus.status(error)
    assert bus.servo(1).get(name) == before


@P1
def test_protocol_1_refuses_half_items_undefined_addresses_and_reads_outside_the_table(bus):
    assert bus.send(bus.instruction(0x03, h("1E 00")), 6) == h("FF FF 01 02 08 F4")  # the low byte of Goal Position
    assert bus.send(bus.instruction(0x03, h("13 00")), 6) == bus.status(0x08)  # reserved address 19
    assert bus.send(bus.instruction(0x02, h("48 04")), 6) == bus.status(0x08)  # 72 … 75: past the table's end
    assert bus.send(bus.instruction(0x02, h("00 04")), 10) == bus.status(params=h("40 01 28 01"))  # model, fw, ID


@P1
def test_protocol_1_lock_keeps_the_eeprom_until_power_off(bus):
    assert bus.write("lock", 1) == 0
    assert bus.write("return_delay_time", 10) == 0x08
    assert bus.write("lock", 0) == 0x08
    assert bus.write("led", 1) == 0  # RAM stays writable
    assert bus.read("return_delay_time") == 250


@P2
@pytest.mark.parametrize(
    ("address", "data", "error"),
    [
        (68, "03", 0x04),  # Status Return Level 3: Data Range Error
        (11, "02", 0x04),  # Operating Mode 2 is none of 0, 1, 3, 4, 5, 16
        (116, "00 08", 0x05),  # two bytes of the 4-byte Goal Position: Data Length Error
        (0, "2A 00", 0x07),  # Model Number is read-only: Access Error
        (132, "00 00 00 00", 0x07),  # Present Position too
        (14, "00", 0x07),  # reserved address
        (168, "01 00", 0x04),  # Indirect Address 1 must name a RAM address (64 ~ 661)
    ],
)
def test_protocol_2_refuses_bad_writes_and_applies_nothing(bus, address, data, error):
    before = bytes(bus.servo(1).memory)
    packet = bus.instruction(0x03, address.to_bytes(2, "little") + h(data))
    assert bus.send(packet, 11) == bus.status(error)
    assert bytes(bus.servo(1).memory)[:120] == before[:120]  # after 120: the clock and the shaft


@P2
def test_protocol_2_eeprom_is_writable_only_with_the_torque_off(bus):
    assert bus.write("torque_enable", 1) == 0
    assert bus.write("return_delay_time", 0) == 0x07
    assert bus.write("torque_enable", 0) == 0
    assert bus.write("return_delay_time", 0) == 0 and bus.read("return_delay_time") == 0


@P2
def test_protocol_2_refuses_goals_outside_the_limits_with_the_data_limit_error(bus):
    assert bus.write("max_position_limit", 3000) == 0 and bus.write("min_position_limit", 1000) == 0
    assert bus.write("goal_position", 3001) == 0x06
    assert bus.write("goal_position", 999) == 0x06
    assert bus.write("goal_position", 3000) == 0 and bus.read("goal_position") == 3000
    assert bus.write("goal_velocity", 361) == 0x06  # Velocity Limit 360
    assert bus.write("goal_pwm", -886) == 0x04  # beyond the item's own range (±885)
    assert bus.write("pwm_limit", 500) == 0 and bus.write("goal_pwm", -501) == 0x06
    bus.write("operating_mode", 4)  # Extended Position Control Mode: the position limits do not apply
    assert bus.write("goal_position", 3 * 4096) == 0


@P2
def test_protocol_2_refuses_reads_outside_the_table(bus):
    assert bus.send(bus.instruction(0x02, h("94 02 04 00")), 11) == bus.status(0x07)  # 660 … 663
    assert bus.send(bus.instruction(0x02, h("0E 00 01 00")), 11) == bus.status(0x07)  # reserved 14
    whole = bus.send(bus.instruction(0x02, h("00 00 0E 00")), 25)  # 0 … 13 (EEPROM, reserved bytes read 0)
    assert whole == bus.status(params=h("41 01 00 00 00 00 2D 01 01 FA 00 03 FF 02"))


@P2
def test_indirect_data_reaches_the_address_it_names(bus):
    # e-Manual example 1: LED(65) through Indirect Data 1(224)
    assert bus.write("indirect_address_1", 65) == 0 and bus.write("indirect_data_1", 1) == 0
    assert bus.read("led") == 1
    # example 2: the 4-byte Goal Position(116) through Indirect Data 2 … 5
    for k in range(4):
        assert bus.write(f"indirect_address_{2 + k}", 116 + k) == 0
    result, error = bus.sdk.write4ByteTxRx(bus.port, 1, 225, 1024)
    assert (result, error) == (COMM_SUCCESS, 0) and bus.read("goal_position") == 1024
    value, result, error = bus.sdk.read4ByteTxRx(bus.port, 1, 225)
    assert (value, result, error) == (1024, COMM_SUCCESS, 0)
    assert bus.sdk.write2ByteTxRx(bus.port, 1, 225, 7)[1] == 0x05  # half of Goal Position: Data Length Error


# --- The control tables ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize("protocol", [1, 2])
def test_the_tables_hold_every_item_of_the_emanual_without_overlap(protocol):
    table = TABLES[protocol]
    items = sorted(table.items, key=lambda item: item.address)
    assert all(a.end <= b.address for a, b in itertools.pairwise(items))
    assert all(item.valid(item.initial) or not item.writable for item in items)
    expected = {1: (39, 74, 24), 2: (52 + 112, 662, 64)}[protocol]  # items, size, start of RAM
    assert (len(items), table.size, min(i.address for i in items if not i.eeprom)) == expected
    spot = {
        1: {"return_delay_time": (5, 1, "RW", 250), "punch": (48, 2, "RW", 0), "present_voltage": (42, 1, "R", 120)},
        2: {"goal_position": (116, 4, "RW", 2048), "min_voltage_limit": (34, 2, "RW", 95), "moving": (122, 1, "R", 0)},
    }[protocol]
    for name, fields in spot.items():
        item = table.field(name)
        assert (item.address, item.size, item.access, item.initial) == fields


@BOTH
def test_every_item_reads_its_factory_value_through_the_sdk(bus):
    moving = {"realtime_tick"}
    for item in TABLES[bus.protocol].items:
        if item.name not in moving:
            assert bus.read(item.name) == (1 if item.name == "id" else item.initial), item.name


@BOTH
def test_the_shaft_moves_to_its_goal_with_the_torque_on(bus):
    assert bus.write("torque_enable", 1) == 0 and bus.write("goal_position", 2148) == 0
    deadline = time.monotonic() + 3.0
    while bus.read("present_position") != 2148 and time.monotonic() < deadline:
        time.sleep(0.02)
    assert bus.read("present_position") == 2148 and bus.read("moving") == 0


# --- Alarms ------------------------------------------------------------------------------------------------------


@P1
def test_protocol_1_reports_alarms_in_every_status_and_shuts_the_output_down(bus):
    assert bus.write("temperature_limit", 30) == 0x04  # 35 °C now exceeds it: Overheating, already in this status
    assert bus.send(bus.instruction(0x01), 6) == bus.status(0x04)
    assert bus.servo(1).get("torque_limit") == 0  # Shutdown 36 selects overheating: no output


@P2
def test_protocol_2_latches_alarms_until_a_reboot(bus):
    bus.emulator.servos[1].raise_overload()
    assert bus.send(bus.instruction(0x01), 14) == bus.status(0x80, bus.ping_status()[9:-2])
    assert bus.servo(1).get("hardware_error_status") == 0x20
    bus.write("torque_enable", 1)
    assert bus.servo(1).get("torque_enable") == 0  # Shutdown 52 has overload: no torque until a Reboot
    assert bus.send(bus.instruction(0x08), 11) == bus.status()
    assert bus.write("torque_enable", 1) == 0 and bus.read("torque_enable") == 1


# --- Faults ---------------------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("faults", "message"),
    [
        (dict(delay=-0.005), r"delay -5 ms: must be a finite number >= 0"),
        (dict(corrupt_every=-1), r"corrupt every -1: must be a whole number >= 0"),
        (dict(corrupt_every=2.5), r"corrupt every 2.5: must be a whole number"),
        (dict(corrupt_after=-1.0), r"corrupt after -1 s: must be"),
        (dict(silent_after=-0.5), r"silent after -0.5 s: must be"),
        (dict(overload={3: -1.0}), r"overload 3@-1: the time must be"),
    ],
)
def test_faults_refuse_bad_values(faults, message):
    with pytest.raises(HexgaitError, match=message):
        Faults(**faults)


@pytest.mark.parametrize(
    ("faults", "message"),
    [
        (Faults(missing={999}), r"missing ID 999: not one of the servo IDs 1-24"),
        (Faults(overload={999: 1.0}), r"overload 999@1: 999 is not one of the servo IDs 1-24"),
    ],
)
def test_the_emulator_refuses_faults_on_servos_it_does_not_have(faults, message):
    with pytest.raises(HexgaitError, match=message):
        BusEmulator(list(range(1, 25)), 1, faults)


@pytest.mark.parametrize(
    "option",
    [
        ["--delay-ms", "-5"],
        ["--missing", "999"],
        ["--overload", "999@1"],
        ["--overload", "3@-1"],
        ["--silent-after", "-1"],
        ["--corrupt-after", "-1"],
        ["--corrupt-every", "1.5"],
        ["--corrupt-every", "-2"],
    ],
)
def test_the_command_line_refuses_bad_fault_options_in_one_line(option):
    run = subprocess.run(
        [sys.executable, "-m", "hexgait", "hw", "emulate", *option], capture_output=True, text=True, timeout=60
    )
    lines = run.stderr.strip().splitlines()
    assert run.returncode == 2 and len(lines) == 1 and lines[0].startswith("error:"), run.stderr
    assert option[1] in lines[0] and "Traceback" not in run.stderr and run.stdout == ""


# --- A third-party client -----------------------------------------------------------------------------------------


def test_pypot_sees_mx106_servos_in_both_protocols():
    pypot_dynamixel = pytest.importorskip("pypot.dynamixel")
    from pypot.dynamixel.io.io_320 import Dxl320IO

    with BusEmulator([1, 2], 1) as emulator:
        io = pypot_dynamixel.DxlIO(emulator.device, baudrate=1_000_000, timeout=0.1)
        assert io.scan([1, 2, 3]) == [1, 2] and io.get_model([1, 2]) == ("MX-106", "MX-106")
        assert io.get_return_delay_time([1]) == (500,)  # µs
        assert io.get_voltage_limit([1]) == ((6.0, 16.0),)
        io.set_angle_limit({1: (-10.0, 10.0)})
        time.sleep(0.1)  # pypot flushes the port's output before each packet: let the emulator read this one first
        io.set_goal_position({1: 30.0})  # beyond the CCW Angle Limit: refused
        time.sleep(0.1)
        assert io.get_goal_position([1]) == (pytest.approx(0.04, abs=0.1),)
        io.close()
    with BusEmulator([1, 2], 2) as emulator:
        io = Dxl320IO(emulator.device, baudrate=1_000_000, timeout=0.1)
        assert io.scan([1, 2, 3]) == [1, 2]  # pypot has no MX-106(2.0) table: pings only
        io.close()
