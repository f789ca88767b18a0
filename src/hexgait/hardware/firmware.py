"""What differs between the MX-106's two firmwares for the driver, one class each: firmware 1.0 speaks Protocol 1.0,
firmware 2.0 Protocol 2.0. Their control tables, which status error bits report alarms rather than refusals, how the
state block decodes, what the load reading means in N·m, how a servo is pinged, how a group of servos is read, how
a status packet's data is taken, and which modes follow Goal Position within which limits. The bus and the walker ask
the firmware; they never test the protocol number.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Any, ClassVar

from hexgait import mx106
from hexgait.description import Servo
from hexgait.errors import HexgaitError
from hexgait.hardware.control_table import (
    MX106_P1,
    MX106_P2,
    P1_OVERHEAT,
    P1_OVERLOAD,
    P1_VOLTAGE,
    P2_ALERT,
    ControlTable,
    alarms,
)
from hexgait.hardware.protocol import PING


@dataclass(frozen=True)
class GoalRange:
    """The Goal Positions a servo's firmware accepts now: its mode, the bounds in ticks (None when the mode does not
    follow Goal Position at all) and the control table items they come from."""

    mode: str
    low: int | None
    high: int | None
    source: str


@dataclass(frozen=True)
class StateReading:
    """One servo's state block decoded: position (ticks), speed (rad/s, servo sense), load (the firmware's own unit:
    a fraction of the maximum torque in 1.0, amperes in 2.0), temperature (°C)."""

    position: int
    speed: float
    load: float
    temperature: int


class Firmware(ABC):
    """One firmware of the MX-106 and the protocol it speaks."""

    protocol: ClassVar[int]
    table: ClassVar[ControlTable]
    alarm_bits: ClassVar[int]  # status error bits that report an alarm instead of refusing the instruction
    position_mode: ClassVar[str]  # the mode the walk needs, as the e-Manual names it
    goal_limit_items: ClassVar[tuple[str, ...]]  # the control table items that bound Goal Position

    @abstractmethod
    def ping_once(self, packet: Any, port: Any, servo_id: int) -> tuple[int, int]:
        """(SDK result, status error byte) of one Ping."""

    @abstractmethod
    def group_read_tx(self, sdk: Any, packet: Any, port: Any, ids: list[int], address: int, length: int) -> int:
        """Send the one instruction that asks every servo of ``ids`` for the same block; the SDK's result."""

    def status_rx(self, sdk: Any, packet: Any, port: Any, servo_id: int) -> tuple[int, int, bytes]:
        """(SDK result, status error byte, data) of the next status packet from ``servo_id``, packets from other
        servos skipped as the SDK's ``readRx`` does. The data is the packet's whole parameter field: the SDK cuts it
        to the length asked for, so that a late reply to an earlier, longer request would pass for the answer."""
        while True:
            received, result = self._rx_packet(packet, port)
            if result != sdk.COMM_SUCCESS or received[self._id_at] == servo_id:
                break
        if result != sdk.COMM_SUCCESS:
            return result, 0, b""
        return result, received[self._error_at], self._parameters(received)

    _id_at: ClassVar[int]  # the ID's index in a status packet
    _error_at: ClassVar[int]  # the error byte's index

    @abstractmethod
    def _rx_packet(self, packet: Any, port: Any) -> tuple[list[int], int]:
        """The SDK's own reception of one status packet: (its bytes, the SDK result)."""

    @abstractmethod
    def _parameters(self, received: list[int]) -> bytes:
        """The parameter field of a status packet, as long as its length field says."""

    @abstractmethod
    def decode_state(self, block: bytes) -> StateReading:
        """The state block (:attr:`ControlTable.state_block`) of one servo."""

    @abstractmethod
    def torque(self, load: float, servo: Servo) -> float:
        """The output torque, N·m, that a load reading stands for."""

    @abstractmethod
    def alarms(self, error: int, hardware_error_status: Any) -> list[str]:
        """The alarms a status error byte reports; ``hardware_error_status`` reads that item when the firmware
        keeps its alarms there."""

    @abstractmethod
    def goal_range(self, row: dict[str, int]) -> GoalRange:
        """What Goal Positions the firmware accepts, from :attr:`goal_limit_items` read from the servo."""


class Firmware1(Firmware):
    """MX-106 firmware 1.0, Protocol 1.0: Bulk Read, Present Load, CW/CCW Angle Limit."""

    protocol = 1
    table = MX106_P1
    alarm_bits = P1_OVERLOAD | P1_OVERHEAT | P1_VOLTAGE
    position_mode = "Joint Mode"
    goal_limit_items = ("cw_angle_limit", "ccw_angle_limit")

    def ping_once(self, packet: Any, port: Any, servo_id: int) -> tuple[int, int]:
        # The SDK's 1.0 ping reads the model number too, which a servo at Status Return Level 0 never answers.
        _reply, result, error = packet.txRxPacket(port, [0xFF, 0xFF, servo_id, 2, PING, 0])
        return result, error

    def group_read_tx(self, sdk: Any, packet: Any, port: Any, ids: list[int], address: int, length: int) -> int:
        # The SDK's own Bulk Read packet: its GroupBulkRead wrapper passes Protocol 2.0's arguments to Protocol 1.0's
        # bulkReadTx in dynamixel-sdk 3.8 and 4.x. The replies are taken one by one, keeping each error byte.
        param = [byte for servo_id in ids for byte in (length, servo_id, address)]
        return int(packet.bulkReadTx(port, param, len(param)))

    _id_at, _error_at = 2, 4  # FF FF ID LENGTH ERROR PARAMETERS… CHECKSUM

    def _rx_packet(self, packet: Any, port: Any) -> tuple[list[int], int]:
        received, result = packet.rxPacket(port)
        return received, int(result)

    def _parameters(self, received: list[int]) -> bytes:
        return bytes(received[5 : 5 + received[3] - 2])  # LENGTH counts the error byte and the checksum

    def decode_state(self, block: bytes) -> StateReading:
        # position 36, speed 38, load 40, voltage 42, temperature 43; speed and load: 10 bits and a direction bit
        speed_raw, load_raw = int.from_bytes(block[2:4], "little"), int.from_bytes(block[4:6], "little")
        speed = (speed_raw & 1023) * mx106.SPEED_UNIT_P1 * (-1 if speed_raw & 1024 else 1)
        load = (load_raw & 1023) / mx106.LOAD_FULL_SCALE_P1 * (-1 if load_raw & 1024 else 1)
        position = self.table.field("present_position").decode(block[0:2])  # signed: negative in multi-turn mode
        return StateReading(position, speed, load, block[7])

    def torque(self, load: float, servo: Servo) -> float:
        return load * servo.stall_torque  # Present Load is a share of the maximum (stall) torque

    def alarms(self, error: int, hardware_error_status: Any) -> list[str]:
        return alarms(1, error)

    def goal_range(self, row: dict[str, int]) -> GoalRange:
        """Wheel Mode (both angle limits 0), Multi-turn Mode (both 4095), or Joint Mode between them."""
        cw, ccw = row["cw_angle_limit"], row["ccw_angle_limit"]
        goal = self.table.field("goal_position")
        if cw == ccw == 0:
            return GoalRange("Wheel Mode", None, None, "CW/CCW Angle Limit 0/0")
        if cw == ccw == mx106.TICKS_PER_TURN - 1:
            return GoalRange("Multi-turn Mode", goal.low, goal.high, "CW/CCW Angle Limit 4095/4095")
        return GoalRange("Joint Mode", cw, ccw, "CW/CCW Angle Limit")


_P2_MODES = {
    0: "Current Control Mode",
    1: "Velocity Control Mode",
    3: "Position Control Mode",
    4: "Extended Position Control Mode",
    5: "Current-based Position Control Mode",
    16: "PWM Control Mode",
}


class Firmware2(Firmware):
    """MX-106 firmware 2.0, Protocol 2.0: Sync Read, Present Current, Operating Mode and Min/Max Position Limit."""

    protocol = 2
    table = MX106_P2
    alarm_bits = P2_ALERT
    position_mode = "Position Control Mode"
    goal_limit_items = ("operating_mode", "max_position_limit", "min_position_limit")

    def ping_once(self, packet: Any, port: Any, servo_id: int) -> tuple[int, int]:
        _model, result, error = packet.ping(port, servo_id)
        return result, error

    def group_read_tx(self, sdk: Any, packet: Any, port: Any, ids: list[int], address: int, length: int) -> int:
        group = sdk.GroupSyncRead(port, packet, address, length)
        for servo_id in ids:
            group.addParam(servo_id)
        return int(group.txPacket())

    _id_at, _error_at = 4, 8  # FF FF FD 00 ID LEN_L LEN_H INSTRUCTION ERROR PARAMETERS… CRC_L CRC_H

    def _rx_packet(self, packet: Any, port: Any) -> tuple[list[int], int]:
        received, result = packet.rxPacket(port, False)  # byte stuffing removed, the length field amended
        return received, int(result)

    def _parameters(self, received: list[int]) -> bytes:
        length = received[5] | received[6] << 8  # counts the instruction, the error byte and the CRC
        return bytes(received[9 : 9 + length - 4])

    def decode_state(self, block: bytes) -> StateReading:
        # current 126, velocity 128, position 132, …, temperature 146
        load = int.from_bytes(block[0:2], "little", signed=True) * mx106.CURRENT_UNIT_P2
        speed = int.from_bytes(block[2:6], "little", signed=True) * mx106.SPEED_UNIT_P2
        return StateReading(int.from_bytes(block[6:10], "little", signed=True), speed, load, block[20])

    def torque(self, load: float, servo: Servo) -> float:
        return load * servo.torque_constant  # Present Current through the datasheet's torque constant

    def alarms(self, error: int, hardware_error_status: Any) -> list[str]:
        hardware = int(hardware_error_status())
        return alarms(2, hardware) or [f"Hardware Error Status 0x{hardware:02X}"]

    def goal_range(self, row: dict[str, int]) -> GoalRange:
        """Min/Max Position Limit bound the goal in Position Control Mode only; modes 4 and 5 take the extended
        range; the others ignore Goal Position."""
        mode = row["operating_mode"]
        name = _P2_MODES.get(mode, f"Operating Mode {mode}")
        goal = self.table.field("goal_position")
        if mode == 3:
            return GoalRange(name, row["min_position_limit"], row["max_position_limit"], "Min/Max Position Limit")
        if mode in (4, 5):
            return GoalRange(name, goal.low, goal.high, "the extended position range")
        return GoalRange(name, None, None, f"Operating Mode {mode}")


FIRMWARES: dict[int, Firmware] = {firmware.protocol: firmware for firmware in (Firmware1(), Firmware2())}


def firmware(protocol: int) -> Firmware:
    """The firmware that speaks ``protocol``."""
    if protocol not in FIRMWARES:
        raise HexgaitError(f"protocol {protocol}: must be 1 (MX-106T firmware 1.0) or 2 (firmware 2.0)")
    return FIRMWARES[protocol]
