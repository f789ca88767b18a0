"""A software chain of MX-106 servos behind a pseudo-terminal, speaking Protocol 1.0 or 2.0 byte for byte.

The official SDK (and `hexgait hw walk --port`) opens the pty's device path exactly as it would a USB adapter. Each
servo holds the whole control table of :mod:`hexgait.hardware.control_table` and answers as the ROBOTIS e-Manual
describes (https://emanual.robotis.com/docs/en/dxl/protocol1/, .../protocol2/, .../mx/mx-106/, .../mx/mx-106-2/):

- Instructions: Ping (broadcast too: every servo answers, in ID order), Read, Write, Reg Write and Action, Factory
  Reset, Sync Write, Bulk Read; with Protocol 2.0 also Reboot, Clear, Sync Read and Bulk Write. Any other is answered
  with the Instruction Error.
- Status Return Level: 0 answers Ping only, 1 Ping and the reads (Read, Sync Read, Bulk Read), 2 everything. An
  instruction to the broadcast ID is never answered, except Ping.
- Return Delay Time: each status packet leaves after Return Delay Time × 2 µs (factory 250: 500 µs).
- A Write is applied whole or not at all. It is refused when it does not cover whole items (2.0: Data Length Error
  0x05), touches a read-only or undefined address or, in 2.0, an EEPROM item with the torque on, or any EEPROM item
  after Lock (1.0) (2.0: Access Error 0x07), sets a value outside the item's range (2.0: Data Range Error 0x04), or
  a goal outside the limits of the control table: CW/CCW Angle Limit in Joint Mode (1.0: Angle Limit Error 0x02),
  Min/Max Position Limit in Position Control Mode, Velocity, PWM, Current and Acceleration Limits (2.0: Data Limit
  Error 0x06). Protocol 1.0 has no length or access error: its Range Error (0x08) stands for them, as for values out
  of range. Reads outside the table, or starting on a reserved address, are refused with the same access (2.0) or
  range (1.0) error; reads across reserved bytes between items return zeros. Indirect Data reads and writes reach the
  bytes their Indirect Addresses name.
- A packet whose checksum (1.0) or CRC (2.0) fails is answered, by the servo its ID field names, with the Checksum
  Error bit 0x10 (1.0) or CRC Error 0x03 (2.0), under the same Status Return Level rule as the instruction byte it
  carries. The e-Manual defines both errors ("the checksum of the transmitted instruction packet is incorrect") but
  not whether such a packet is answered; answering is the reading under which the errors can ever be seen.
- Framing: bytes before a header, and a header whose ID or length no packet has (a stray 0xFF), are skipped; an
  incomplete packet followed by 50 ms of silence is dropped up to the next header, so garbage never eats the packet
  after it.
- Alarms: the input voltage outside Min/Max Voltage Limit, the temperature above Temperature Limit, and the overload
  fault. Protocol 1.0 reports them in every status; where Shutdown selects them the output drops to 0 (Torque Limit
  cleared). Protocol 2.0 latches them in Hardware Error Status, sets the alert bit 0x80 of every status, and where
  Shutdown selects them clears Torque Enable until a Reboot.
- Without a body, the shaft moves toward its goal with the torque on (Joint and Multi-turn Mode; Position, Extended
  Position and Current-based Position Control Mode) at the no-load speed of 45 rpm, or Moving Speed (1.0) / Profile
  Velocity (2.0) when lower, and reports no load. Not modelled: wheel, velocity, current and PWM control (the shaft
  holds), acceleration profiles, offsets, resolution divider, drive mode, secondary ID, bus watchdog, the Baud Rate
  item (a pty carries any rate; the bus's timing is the wire's, below).
- With a body (:class:`~hexgait.hardware.plant.Body`, a simulated robot), each shaft is one of its joints: the
  goal is the joint's position target, approached at most at Moving Speed / velocity-based Profile Velocity where
  they are set; the torque is capped at 1.0's Torque Limit share of the maximum (stall) torque, or at 2.0's Goal
  Current through the torque constant in Current-based Position Control; with the torque off, or in a mode that
  ignores Goal Position, the joint is limp. Present Position and speed are the joint's; Present Load (1.0: the
  share of the stall torque, 1,023 at 100 %, bit 10 for clockwise) and Present Current (2.0: torque / Kt in
  3.36 mA units) are its actuator's torque; Present Voltage is the datasheet's supply voltage and Present
  Temperature the control table's 35 °C, both constant (neither is modelled); Present PWM is not modelled (0).
  When the body stops (it cannot keep up with real time), the bus falls silent.
- With a baud rate given (:class:`~hexgait.hardware.wire.Wire`), every packet costs the time its bytes take on a
  half-duplex line: an instruction is executed when its last byte has arrived, and each status packet is released
  when its last byte would have reached the host.

Faults on demand (:class:`Faults`): servos that never answer, every N-th status packet corrupted, replies delayed,
the whole bus going silent after some time, a servo raising an overload alarm after some time.
"""

from __future__ import annotations

import math
import os
import select
import threading
import time
import tty
from collections.abc import Callable, Collection, Iterable
from dataclasses import dataclass, field

from hexgait import mx106
from hexgait.errors import HexgaitError
from hexgait.hardware.control_table import (
    P1_OVERHEAT,
    P1_OVERLOAD,
    P1_VOLTAGE,
    P2_ALERT,
    P2_OVERHEAT,
    P2_OVERLOAD,
    P2_VOLTAGE,
    TABLES,
    ControlTable,
    Item,
)
from hexgait.hardware.plant import Body, ServoJoint, ShaftState
from hexgait.hardware.protocol import (
    ACTION,
    BROADCAST,
    BULK_READ,
    BULK_WRITE,
    CLEAR,
    ERRORS,
    FACTORY_RESET,
    P2_RESULT_FAIL,
    PING,
    READ,
    REBOOT,
    REG_WRITE,
    SYNC_READ,
    SYNC_WRITE,
    WRITE,
    ErrorCodes,
    Packet,
    decode,
    encode,
)
from hexgait.hardware.wire import Wire

MAX_SPEED_TICKS = mx106.ticks_per_second(45.0)  # ticks/s at 45 rpm, the no-load speed at 12 V
_RESYNC_SILENCE = 0.05  # s without a byte after which an incomplete packet is given up
_RETURN_DELAY_UNIT = 2e-6  # s per unit of Return Delay Time
_READS = (READ, SYNC_READ, BULK_READ)  # answered from Status Return Level 1
_CLEAR_KEY = bytes([0x01, 0x44, 0x58, 0x4C, 0x22])  # Clear's parameters: reset the multi-turn count
_FOLLOWS_GOAL_P2 = (3, 4, 5)  # Operating Modes that drive the shaft to Goal Position
_CURRENT_BASED_POSITION = 5  # the Operating Mode whose Goal Current caps the torque
Reply = tuple["EmulatedServo", bytes]


@dataclass
class Faults:
    """What goes wrong on the emulated bus. Values are checked on creation, IDs by :class:`BusEmulator`.

    Attributes:
        missing: IDs of servos that never answer (and ignore writes).
        corrupt_every: corrupt one byte of every N-th status packet (0: never).
        corrupt_after: corrupt every status packet from this many seconds after the first packet (None: never).
        delay: seconds before each reply, on top of the servos' Return Delay Time.
        silent_after: the whole bus stops answering this many seconds after the first packet (None: never).
        overload: servo ID → seconds after the first packet when it raises an overload alarm.
    """

    missing: set[int] = field(default_factory=set)
    corrupt_every: int = 0
    corrupt_after: float | None = None
    delay: float = 0.0
    silent_after: float | None = None
    overload: dict[int, float] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not _whole(self.corrupt_every) or self.corrupt_every < 0:
            raise HexgaitError(f"corrupt every {self.corrupt_every!r}: must be a whole number >= 0 (0: never)")
        self.corrupt_every = int(self.corrupt_every)
        if not _seconds(self.delay):
            raise HexgaitError(f"delay {self.delay * 1000:g} ms: must be a finite number >= 0")
        for what, seconds in (("corrupt after", self.corrupt_after), ("silent after", self.silent_after)):
            if seconds is not None and not _seconds(seconds):
                raise HexgaitError(f"{what} {seconds:g} s: must be a finite number >= 0 (or never)")
        for servo, after in self.overload.items():
            if not _seconds(after):
                raise HexgaitError(f"overload {servo}@{after:g}: the time must be a finite number >= 0 s")

    def check_ids(self, ids: Collection[int]) -> None:
        """Refuse a missing or overloaded servo that is not one of ``ids``."""
        for servo in sorted(self.missing):
            if servo not in ids:
                raise HexgaitError(f"missing ID {servo}: not one of the servo IDs {_id_ranges(ids)}")
        for servo, after in self.overload.items():
            if servo not in ids:
                raise HexgaitError(f"overload {servo}@{after:g}: {servo} is not one of the servo IDs {_id_ranges(ids)}")


def _sleep_until(moment: float) -> float:
    """Sleep until ``moment`` (``time.monotonic`` seconds); the moment."""
    time.sleep(max(0.0, moment - time.monotonic()))
    return moment


def _whole(value: object) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and float(value).is_integer()


def _seconds(value: float) -> bool:
    return math.isfinite(value) and value >= 0


def _id_ranges(ids: Collection[int]) -> str:
    """IDs written as runs: 1-24 for 1, 2, …, 24; 1-3, 7 for 1, 2, 3, 7."""
    runs: list[list[int]] = []
    for servo in sorted(ids):
        if runs and servo == runs[-1][-1] + 1:
            runs[-1].append(servo)
        else:
            runs.append([servo])
    return ", ".join(f"{run[0]}-{run[-1]}" if len(run) > 1 else str(run[0]) for run in runs)


class EmulatedServo:
    """One MX-106: its control table, a shaft that moves toward its goal — by itself, or as the ``joint`` of a
    body — and its firmware's rules for writes."""

    def __init__(self, servo_id: int, table: ControlTable, joint: ServoJoint | None = None) -> None:
        self.table = table
        self.errors: ErrorCodes = ERRORS[table.protocol]
        self.memory = bytearray(table.size)
        self.joint = joint
        self.position = 2048.0 if joint is None else joint.read().position  # ticks: where the shaft is
        self.overloaded = False
        self.registered: tuple[int, bytes] | None = None  # a Reg Write waiting for Action
        self._started = self._updated = time.monotonic()
        self._load(self.table.items)
        self.set("id", servo_id)
        self._drive()

    @property
    def id(self) -> int:
        return self.get("id")

    def get(self, name: str) -> int:
        item = self.table.field(name)
        return item.decode(self.memory[item.address : item.end])

    def set(self, name: str, value: int) -> None:
        item = self.table.field(name)
        self.memory[item.address : item.end] = item.encode(value)

    def answers(self, instruction: int | None) -> bool:
        """Whether the Status Return Level lets this instruction be answered."""
        level = self.get("status_return_level")
        return instruction == PING or level == 2 or (level == 1 and instruction in _READS)

    def return_delay(self) -> float:
        """Seconds between an instruction and this servo's status packet."""
        return self.get("return_delay_time") * _RETURN_DELAY_UNIT

    def alarm_bits(self) -> int:
        """The alarm bits of a status error byte: 1.0 the present alarms, 2.0 the alert bit."""
        self.update()
        if self.table.protocol == 2:
            return P2_ALERT if self.get("hardware_error_status") else 0
        return self._alarms()

    def read(self, address: int, length: int) -> bytes | None:
        """``length`` bytes from ``address``, or None when the read leaves the table or starts on no item."""
        self.update()
        if length < 1 or address + length > self.table.size or self.table.covering(address) is None:
            return None
        return bytes(self.memory[self._target(a)] for a in range(address, address + length))

    def write(self, address: int, data: bytes) -> int:
        """Apply a Write of ``data`` at ``address`` whole, or refuse it: the error code (0: applied)."""
        writes, error = self.check(address, data)
        if not error:
            self._apply(writes)
        return error

    def check(self, address: int, data: bytes) -> tuple[list[tuple[Item, int]], int]:
        """The items and values a Write would set, or the error code that refuses it."""
        self.update()
        writes: list[tuple[Item, int]] = []
        for run_address, run in self._runs(address, data):
            items, error = self._items(run_address, run)
            if error:
                return [], error
            writes += items
        for item, value in writes:
            error = self._refusal(item, value)
            if error:
                return [], error
        return writes, 0

    def power_on(self) -> None:
        """The RAM area back to its power-on values (Reboot); the goal where the shaft is."""
        self.overloaded = False
        self.registered = None
        self._load(item for item in self.table.items if not item.eeprom)
        self._drive()

    def factory_reset(self, keep: tuple[str, ...]) -> None:
        """Every item to its factory value except those named in ``keep``."""
        kept = {name: self.get(name) for name in keep}
        self.power_on()
        self._load(item for item in self.table.items if item.eeprom)
        for name, value in kept.items():
            self.set(name, value)

    def raise_overload(self) -> None:
        self.overloaded = True
        self.update()

    def update(self) -> None:
        """Move the shaft toward the goal since the last update (or read where the body's joint is), refresh the
        present values, apply the alarms."""
        now = time.monotonic()
        dt, self._updated = now - self._updated, now
        shaft = self._move(dt) if self.joint is None else self.joint.read()
        self.position = shaft.position
        self._report(shaft, now)
        self._shut_down()

    def _load(self, items: Iterable[Item]) -> None:
        for item in items:
            self.set(item.name, item.initial)
        self.set("present_position", round(self.position))
        self.set("goal_position", round(self.position))

    def _target(self, address: int) -> int:
        """The address whose byte an access at ``address`` reaches: an Indirect Data byte is redirected."""
        indirect = self.table.indirect_address(address)
        return address if indirect is None else self.get(indirect.name)

    def _runs(self, address: int, data: bytes) -> list[tuple[int, bytes]]:
        """The bytes of a Write as runs of consecutive target addresses (Indirect Data redirected)."""
        runs: list[tuple[int, bytearray]] = []
        for offset, byte in enumerate(data):
            target = self._target(address + offset)
            if runs and runs[-1][0] + len(runs[-1][1]) == target:
                runs[-1][1].append(byte)
            else:
                runs.append((target, bytearray([byte])))
        return [(start, bytes(run)) for start, run in runs] or [(address, b"")]

    def _items(self, address: int, data: bytes) -> tuple[list[tuple[Item, int]], int]:
        """The whole items ``data`` covers from ``address`` with their values, or the length or access error."""
        items = []
        offset = 0
        while offset < len(data):
            item = self.table.covering(address + offset)
            if item is None:
                return [], self.errors.access
            if item.address != address + offset or item.end > address + len(data):
                return [], self.errors.length
            items.append((item, item.decode(data[offset : offset + item.size])))
            offset += item.size
        return items, (0 if items else self.errors.length)

    def _refusal(self, item: Item, value: int) -> int:
        """The error code that refuses setting ``item`` to ``value`` (0: allowed)."""
        if not item.writable or self._locked(item):
            return self.errors.access
        if not item.valid(value):
            return self.errors.range
        low, high, error = self._bounds(item.name)
        return 0 if low <= value <= high else error

    def _locked(self, item: Item) -> bool:
        """EEPROM is locked by the torque (2.0) or by Lock (1.0), which only a power cycle releases."""
        if self.table.protocol == 2:
            return item.eeprom and bool(self.get("torque_enable"))
        return bool(self.get("lock")) and (item.eeprom or item.name == "lock")

    def _bounds(self, name: str) -> tuple[float, float, int]:
        """The bounds the mode and the limits in the table set on ``name`` now (±inf where none), and the error
        code that enforces them."""
        limit = self.errors.limit
        if self.table.protocol == 1:
            mode = self._mode_p1()
            if name == "goal_position" and mode == "joint":
                return self.get("cw_angle_limit"), self.get("ccw_angle_limit"), limit
            if name == "moving_speed" and mode != "wheel":
                return 0, 1023, self.errors.range
            return -math.inf, math.inf, 0
        if name == "goal_position" and self.get("operating_mode") == 3:
            return self.get("min_position_limit"), self.get("max_position_limit"), limit
        symmetric = {"goal_pwm": "pwm_limit", "goal_current": "current_limit", "goal_velocity": "velocity_limit"}
        if name in symmetric:
            bound = self.get(symmetric[name])
            return -bound, bound, limit
        if name == "profile_acceleration" and not self.get("drive_mode") & 0x04:  # a velocity-based profile
            return 0, self.get("acceleration_limit"), limit
        return -math.inf, math.inf, 0

    def _mode_p1(self) -> str:
        """Wheel Mode (both angle limits 0), Multi-turn Mode (both 4095) or Joint Mode."""
        limits = (self.get("cw_angle_limit"), self.get("ccw_angle_limit"))
        return {(0, 0): "wheel", (4095, 4095): "multi-turn"}.get(limits, "joint")

    def _apply(self, writes: list[tuple[Item, int]]) -> None:
        for item, value in writes:
            self.set(item.name, value)
        self._shut_down()
        self._drive()

    def _move(self, dt: float) -> ShaftState:
        """The shaft without a body, stepped toward the goal over ``dt`` s: no load."""
        if not self._drives_goal() or dt <= 0:
            return ShaftState(self.position, 0.0, 0.0)
        reach = min(MAX_SPEED_TICKS, self._profile_speed()) * dt
        step = max(-reach, min(reach, self.get("goal_position") - self.position))
        return ShaftState(self.position + step, step / dt, 0.0)

    def _drive(self) -> None:
        """Command the body's joint as the control table says now."""
        if self.joint is not None:
            self.joint.drive(self.get("goal_position"), self._profile_speed(), self._torque_cap(self.joint))

    def _torque_cap(self, joint: ServoJoint) -> float:
        """N·m the shaft may exert: none with the torque off or in a mode that ignores Goal Position; in 1.0 Torque
        Limit's share of the maximum (stall) torque; in 2.0's Current-based Position Control Goal Current through the
        torque constant; else the stall torque."""
        if not self._drives_goal():
            return 0.0
        servo = joint.servo
        if self.table.protocol == 1:
            return servo.stall_torque * self.get("torque_limit") / self.table.field("torque_limit").high
        if self.get("operating_mode") == _CURRENT_BASED_POSITION:
            return abs(self.get("goal_current")) * mx106.CURRENT_UNIT_P2 * servo.torque_constant
        return servo.stall_torque

    def _drives_goal(self) -> bool:
        if not self.get("torque_enable"):
            return False
        if self.table.protocol == 1:
            return self._mode_p1() != "wheel" and self.get("torque_limit") > 0
        return self.get("operating_mode") in _FOLLOWS_GOAL_P2

    def _profile_speed(self) -> float:
        """Ticks/s the goal is approached at: Moving Speed (0.114 rpm) / velocity-based Profile Velocity
        (0.229 rpm); infinite where it is 0 (no limit) or the profile is time-based."""
        if self.table.protocol == 1:
            units, rpm_per_unit = self.get("moving_speed"), mx106.SPEED_UNIT_P1_RPM
        else:
            time_based = self.get("drive_mode") & 0x04
            units, rpm_per_unit = (0 if time_based else self.get("profile_velocity")), mx106.SPEED_UNIT_P2_RPM
        return mx106.ticks_per_second(units * rpm_per_unit) if units else math.inf

    def _report(self, shaft: ShaftState, now: float) -> None:
        """Present Position, speed, load or current, voltage and Moving from the shaft; the Realtime Tick (ms,
        wrapping at 32,767)."""
        position, speed = round(shaft.position), shaft.speed
        self.set("present_position", position)
        self.set("realtime_tick", int((now - self._started) * 1000) % 32768)
        if self.joint is not None:
            self.set(self._voltage_item, round(self.joint.servo.voltage * 10))  # 0.1 V units
        if self.table.protocol == 1:
            units = min(1023, round(abs(speed) / mx106.ticks_per_second(mx106.SPEED_UNIT_P1_RPM)))
            self.set("present_speed", units | (1024 if speed < 0 else 0))  # bit 10: clockwise
            self.set("present_load", self._load_units(shaft.torque))
            self.set("moving", int(position != self.get("goal_position")))
            return
        self.set("present_current", self._current_units(shaft.torque))
        velocity = round(speed / mx106.ticks_per_second(mx106.SPEED_UNIT_P2_RPM))
        self.set("present_velocity", velocity)
        self.set("velocity_trajectory", velocity)
        stepped = self.get("profile_velocity") == 0  # no profile: the trajectory jumps to the goal
        self.set("position_trajectory", self.get("goal_position") if stepped else position)
        self.set("moving", int(abs(velocity) > self.get("moving_threshold")))

    def _load_units(self, torque: float) -> int:
        """1.0's Present Load of a shaft torque (N·m): its share of the maximum (stall) torque, 1,023 at 100 %, bit 10
        for clockwise. The body's actuators never exceed the stall torque (the description refuses a higher limit)."""
        if self.joint is None:
            return 0
        units = round(abs(torque) / self.joint.servo.stall_torque * mx106.LOAD_FULL_SCALE_P1)
        return units | (1024 if torque < 0 else 0)

    def _current_units(self, torque: float) -> int:
        """2.0's Present Current of a shaft torque (N·m): torque / Kt, in 3.36 mA units."""
        if self.joint is None:
            return 0
        return round(torque / self.joint.servo.torque_constant / mx106.CURRENT_UNIT_P2)

    @property
    def _voltage_item(self) -> str:
        return "present_voltage" if self.table.protocol == 1 else "present_input_voltage"

    def _alarms(self) -> int:
        """Present alarm conditions as error bits (the same bits in 1.0's status and 2.0's Hardware Error Status)."""
        voltage = self.get(self._voltage_item)
        bits = 0
        if not self.get("min_voltage_limit") <= voltage <= self.get("max_voltage_limit"):
            bits |= P1_VOLTAGE if self.table.protocol == 1 else P2_VOLTAGE
        if self.get("present_temperature") > self.get("temperature_limit"):
            bits |= P1_OVERHEAT if self.table.protocol == 1 else P2_OVERHEAT
        if self.overloaded:
            bits |= P1_OVERLOAD if self.table.protocol == 1 else P2_OVERLOAD
        return bits

    def _shut_down(self) -> None:
        """Where Shutdown selects a present (1.0) or latched (2.0) alarm: no output (1.0: Torque Limit 0; 2.0:
        Torque Enable 0, which only a Reboot can set again)."""
        if self.table.protocol == 1:
            output = "torque_limit"
            alarm = self._alarms() & self.get("shutdown")
        else:
            output = "torque_enable"
            errors = self.get("hardware_error_status") | self._alarms()
            self.set("hardware_error_status", errors)
            alarm = errors & self.get("shutdown")
        if alarm and self.get(output):
            self.set(output, 0)
            self._drive()


class BusEmulator:
    """A chain of emulated servos serving one pty until :meth:`stop`. ``device`` is the path to open; ``servos``
    maps each servo's ID at start to it. With a ``body`` the servos drive its joints (every ID must be one of its
    servos); with a ``baud`` rate (bits/s) the bus's timing is modelled."""

    def __init__(
        self,
        ids: list[int],
        protocol: int = 1,
        faults: Faults | None = None,
        body: Body | None = None,
        baud: float | None = None,
    ) -> None:
        if protocol not in TABLES:
            raise ValueError(f"protocol {protocol}: must be 1 or 2")
        self.protocol = protocol
        self.faults = faults or Faults()
        self.faults.check_ids(ids)
        self.body = body
        self.wire = None if baud is None else Wire(baud)
        joints = {} if body is None else body.joints
        if body is not None and not set(ids) <= set(joints):
            raise HexgaitError(f"servo IDs {_id_ranges(set(ids) - set(joints))} are not joints of the body")
        self.errors = ERRORS[protocol]
        self.servos = {i: EmulatedServo(i, TABLES[protocol], joints.get(i)) for i in sorted(ids)}
        self.goal_log: list[tuple[float, dict[int, int]]] = []  # every Sync Write of goal positions
        self._master, self._slave = os.openpty()
        tty.setraw(self._slave)  # bytes pass untouched: no echo, no line discipline
        self.device = os.ttyname(self._slave)
        self._buffer = bytearray()
        self._first_packet: float | None = None
        self._overloaded: set[int] = set()
        self._status_count = 0
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._serve, name="dynamixel-emulator", daemon=True)
        self._single: dict[int, Callable[[EmulatedServo, Packet], tuple[int, bytes]]] = {
            PING: self._ping,
            READ: self._read,
            WRITE: self._write,
            REG_WRITE: self._reg_write,
            ACTION: self._action,
            FACTORY_RESET: self._factory_reset,
        }
        self._group: dict[int, Callable[[bytes], list[Reply]]] = {
            SYNC_WRITE: self._sync_write,
            BULK_READ: self._bulk_read,
        }
        if protocol == 2:
            self._single |= {REBOOT: self._reboot, CLEAR: self._clear}
            self._group |= {SYNC_READ: self._sync_read, BULK_WRITE: self._bulk_write}

    def start(self) -> BusEmulator:
        self._thread.start()
        return self

    def stop(self) -> None:
        self._stop.set()
        self._thread.join(timeout=2.0)
        os.close(self._master)
        os.close(self._slave)

    def __enter__(self) -> BusEmulator:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()

    def _serve(self) -> None:
        while not self._stop.is_set():
            readable, _, _ = select.select([self._master], [], [], _RESYNC_SILENCE)
            if not readable:
                self._give_up_incomplete()
                continue
            try:
                self._buffer += os.read(self._master, 4096)
            except OSError:
                return
            self._take_packets()

    def _take_packets(self) -> None:
        while True:
            packet, used = decode(self.protocol, self._buffer)
            del self._buffer[:used]
            if packet is None:
                return
            self._handle(packet, used)

    def _give_up_incomplete(self) -> None:
        """After a silence, an incomplete packet will not be completed: drop its first byte and look again."""
        if self._buffer:
            del self._buffer[:1]
            self._take_packets()

    def _elapsed(self) -> float:
        now = time.monotonic()
        if self._first_packet is None:
            self._first_packet = now
        return now - self._first_packet

    def _handle(self, packet: Packet, size: int) -> None:
        """Execute one packet of ``size`` bytes on the wire (skipped garbage included) and send the replies."""
        if self.body is not None and self.body.failure is not None:
            return  # the body has stopped: the bus is silent
        elapsed = self._elapsed()
        silent = self.faults.silent_after is not None and elapsed >= self.faults.silent_after
        self._raise_overloads(elapsed)
        due = time.monotonic() if self.wire is None else _sleep_until(self.wire.carry(size, time.monotonic()))
        replies = self._corrupt(packet) if packet.corrupt else self._execute(packet)
        if silent or not replies:
            return
        if self.faults.delay:
            time.sleep(self.faults.delay)
            due = time.monotonic()
        damaged = self.faults.corrupt_after is not None and elapsed >= self.faults.corrupt_after
        for servo, reply in replies:
            due += servo.return_delay()  # from the schedule, so that the sleeps' overshoots do not add up
            if self.wire is not None:
                due = self.wire.carry(len(reply), due)
            _sleep_until(due)
            self._status_count += 1
            if damaged or (self.faults.corrupt_every and self._status_count % self.faults.corrupt_every == 0):
                reply = bytes(reply[:-1]) + bytes([reply[-1] ^ 0x5A])  # the checksum or CRC no longer matches
            os.write(self._master, reply)

    def _raise_overloads(self, elapsed: float) -> None:
        """Each overload fault once, when its time has come."""
        for servo_id, after in self.faults.overload.items():
            if elapsed >= after and servo_id not in self._overloaded:
                self._overloaded.add(servo_id)
                self.servos[servo_id].raise_overload()

    def _addressed(self, servo_id: int) -> list[EmulatedServo]:
        """The answering servos an instruction to ``servo_id`` reaches (all of them for the broadcast ID)."""
        return [
            servo
            for start_id, servo in self.servos.items()
            if start_id not in self.faults.missing and servo_id in (BROADCAST, servo.id)
        ]

    def _status(self, servo: EmulatedServo, params: bytes = b"", error: int = 0, device: int | None = None) -> bytes:
        """A status packet from ``servo`` (as ``device``, by default its ID): ``error`` with its alarm bits."""
        device = servo.id if device is None else device
        return encode(self.protocol, device, error | servo.alarm_bits(), params, status=True)

    def _corrupt(self, p: Packet) -> list[Reply]:
        """A packet with a bad checksum or CRC: the checksum error from the servo its ID names, if it may answer."""
        if p.id == BROADCAST:
            return []
        return [
            (s, self._status(s, error=self.errors.checksum)) for s in self._addressed(p.id) if s.answers(p.instruction)
        ]

    def _execute(self, p: Packet) -> list[Reply]:
        if p.instruction in self._group:
            return self._group[p.instruction](p.params)
        run = self._single.get(p.instruction, self._unknown) if p.instruction is not None else self._unknown
        replies = []
        for servo in self._addressed(p.id):
            # the status carries the ID and obeys the Status Return Level the instruction found
            device, answers = servo.id, (p.id != BROADCAST or p.instruction == PING) and servo.answers(p.instruction)
            error, params = run(servo, p)
            if answers:
                replies.append((servo, self._status(servo, params, error, device)))
        return replies

    def _unknown(self, servo: EmulatedServo, p: Packet) -> tuple[int, bytes]:
        return self.errors.instruction, b""

    def _ping(self, servo: EmulatedServo, p: Packet) -> tuple[int, bytes]:
        if self.protocol == 1:
            return 0, b""
        return 0, servo.get("model_number").to_bytes(2, "little") + bytes([servo.get("firmware")])

    def _address_and_rest(self, params: bytes) -> tuple[int, bytes]:
        """The starting address (1 byte in 1.0, 2 in 2.0) and the parameters after it."""
        width = 1 if self.protocol == 1 else 2
        return int.from_bytes(params[:width], "little"), params[width:]

    def _read(self, servo: EmulatedServo, p: Packet) -> tuple[int, bytes]:
        address, rest = self._address_and_rest(p.params)
        if len(rest) != (1 if self.protocol == 1 else 2):
            return self.errors.length, b""
        return self._read_reply(servo, address, int.from_bytes(rest, "little"))

    def _read_reply(self, servo: EmulatedServo, address: int, length: int) -> tuple[int, bytes]:
        data = servo.read(address, length)
        return (self.errors.access, b"") if data is None else (0, data)

    def _write(self, servo: EmulatedServo, p: Packet) -> tuple[int, bytes]:
        return servo.write(*self._address_and_rest(p.params)), b""

    def _reg_write(self, servo: EmulatedServo, p: Packet) -> tuple[int, bytes]:
        address, data = self._address_and_rest(p.params)
        _, error = servo.check(address, data)
        if not error:
            servo.registered = (address, data)
            servo.set("registered" if self.protocol == 1 else "registered_instruction", 1)
        return error, b""

    def _action(self, servo: EmulatedServo, p: Packet) -> tuple[int, bytes]:
        if servo.registered is None:
            return self.errors.instruction, b""
        address, data = servo.registered
        servo.registered = None
        servo.set("registered" if self.protocol == 1 else "registered_instruction", 0)
        return servo.write(address, data), b""

    def _factory_reset(self, servo: EmulatedServo, p: Packet) -> tuple[int, bytes]:
        """1.0 resets everything; 2.0 by option 0xFF (all; refused to the broadcast ID), 0x01 (but the ID), 0x02
        (but the ID and baud rate)."""
        if self.protocol == 1:
            servo.factory_reset(keep=())
            return 0, b""
        keep = {b"\xff": (), b"\x01": ("id",), b"\x02": ("id", "baud_rate")}.get(p.params)
        if keep is None:
            return self.errors.range, b""
        if p.id == BROADCAST and not keep:
            return 0, b""
        servo.factory_reset(keep)
        return 0, b""

    def _reboot(self, servo: EmulatedServo, p: Packet) -> tuple[int, bytes]:
        servo.power_on()
        return 0, b""

    def _clear(self, servo: EmulatedServo, p: Packet) -> tuple[int, bytes]:
        """Reset the multi-turn count: the position to within one turn, only while the shaft is still."""
        if p.params != _CLEAR_KEY:
            return self.errors.range, b""
        if servo.get("moving"):
            return P2_RESULT_FAIL, b""
        servo.position %= mx106.TICKS_PER_TURN
        servo.update()
        return 0, b""

    def _sync_write(self, params: bytes) -> list[Reply]:
        if self.protocol == 1:
            address, length, body = params[0], params[1], params[2:]
        else:
            address, length, body = (
                int.from_bytes(params[0:2], "little"),
                int.from_bytes(params[2:4], "little"),
                params[4:],
            )
        goals = {}
        for start in range(0, len(body), length + 1):
            servo_id, data = body[start], body[start + 1 : start + 1 + length]
            for servo in self._addressed(servo_id):
                servo.write(address, data)
            if address == TABLES[self.protocol].field("goal_position").address:
                goals[servo_id] = int.from_bytes(data, "little")
        if goals:
            self.goal_log.append((time.monotonic(), goals))
        return []

    def _bulk_write(self, params: bytes) -> list[Reply]:
        """(ID, address, length, data) blocks, 2-byte address and length."""
        start = 0
        while start + 5 <= len(params):
            servo_id = params[start]
            address = int.from_bytes(params[start + 1 : start + 3], "little")
            length = int.from_bytes(params[start + 3 : start + 5], "little")
            for servo in self._addressed(servo_id):
                servo.write(address, params[start + 5 : start + 5 + length])
            start += 5 + length
        return []

    def _sync_read(self, params: bytes) -> list[Reply]:
        address, length = int.from_bytes(params[0:2], "little"), int.from_bytes(params[2:4], "little")
        return self._reads([(servo_id, address, length) for servo_id in params[4:]])

    def _bulk_read(self, params: bytes) -> list[Reply]:
        if self.protocol == 1:  # 0x00, then (length, id, address) triples
            blocks = [(params[i + 1], params[i + 2], params[i]) for i in range(1, len(params) - 2, 3)]
        else:  # (id, address, length) with 2-byte address and length
            blocks = [
                (
                    params[i],
                    int.from_bytes(params[i + 1 : i + 3], "little"),
                    int.from_bytes(params[i + 3 : i + 5], "little"),
                )
                for i in range(0, len(params) - 4, 5)
            ]
        return self._reads(blocks)

    def _reads(self, blocks: list[tuple[int, int, int]]) -> list[Reply]:
        """One status per (ID, address, length), in order; an ID given twice is read once."""
        replies, seen = [], set()
        for servo_id, address, length in blocks:
            if servo_id in seen:
                continue
            seen.add(servo_id)
            for servo in self._addressed(servo_id):
                if servo.answers(READ):
                    error, data = self._read_reply(servo, address, length)
                    replies.append((servo, self._status(servo, data, error)))
        return replies
