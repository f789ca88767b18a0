"""The servo bus, through ROBOTIS's official Dynamixel SDK: ping and scan, torque, one Sync Write of every goal per
tick, and the state read back with Bulk Read (Protocol 1.0) or Sync Read (Protocol 2.0).

Every exchange is retried a bounded number of times; when the retries are spent, :class:`BusError` says which
exchange failed, with which servos, and what the SDK reported.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hexgait.errors import FaultError, HexgaitError
from hexgait.hardware.control_table import (
    CURRENT_UNIT_P2,
    P2_ALERT,
    SPEED_UNIT_P1,
    SPEED_UNIT_P2,
    TABLES,
    alarms,
)

DEFAULT_BAUD = 1_000_000
DEFAULT_RETRIES = 3


class BusError(FaultError):
    """The bus failed after its retries, or a servo raised an alarm."""


@dataclass(frozen=True)
class ServoInfo:
    """What a ping and a read tell about a servo."""

    id: int
    model: int
    firmware: int
    position: int


def _sdk() -> object:
    try:
        import dynamixel_sdk
    except ImportError:
        raise HexgaitError("the servo bus needs ROBOTIS's SDK: pip install 'hexgait[hardware]'") from None
    return dynamixel_sdk


class ServoBus:
    """An open port to a chain of MX-106 servos."""

    def __init__(self, port: str, protocol: int = 1, baud: int = DEFAULT_BAUD, retries: int = DEFAULT_RETRIES) -> None:
        if protocol not in TABLES:
            raise HexgaitError(f"protocol {protocol}: must be 1 (MX-106T firmware 1.0) or 2 (firmware 2.0)")
        self.sdk = _sdk()
        self.protocol, self.table, self.retries = protocol, TABLES[protocol], retries
        self.port = self.sdk.PortHandler(port)
        try:
            opened = self.port.openPort()
        except Exception as exc:  # pyserial raises for a missing device
            raise HexgaitError(f"cannot open port {port!r}: {exc}") from None
        if not opened or not self.port.setBaudRate(baud):
            raise HexgaitError(f"cannot open port {port!r} at {baud} baud")
        self.packet = self.sdk.PacketHandler(float(protocol))

    def close(self) -> None:
        self.port.closePort()

    def _result(self, result: int) -> str:
        return self.packet.getTxRxResult(result)

    def ping(self, servo_id: int) -> tuple[int, int] | None:
        """(model number, status error byte) of a servo, or None when it does not answer."""
        for _ in range(self.retries):
            model, result, error = self.packet.ping(self.port, servo_id)
            if result == self.sdk.COMM_SUCCESS:
                return model, error
            if result == self.sdk.COMM_RX_TIMEOUT:
                continue
        return None

    def scan(self, ids: list[int]) -> dict[int, ServoInfo]:
        """The servos among ``ids`` that answer, with their model, firmware and position."""
        found = {}
        for servo_id in ids:
            pinged = self.ping(servo_id)
            if pinged is None:
                continue
            firmware = self.read(servo_id, "firmware")
            position = self.read(servo_id, "present_position")
            found[servo_id] = ServoInfo(servo_id, pinged[0], firmware, position)
        return found

    def read(self, servo_id: int, name: str) -> int:
        f = self.table.field(name)
        reader = {1: self.packet.read1ByteTxRx, 2: self.packet.read2ByteTxRx, 4: self.packet.read4ByteTxRx}[f.size]
        for _ in range(self.retries):
            value, result, _error = reader(self.port, servo_id, f.address)
            if result == self.sdk.COMM_SUCCESS:
                return int(value)
        raise BusError(f"reading {name} of servo {servo_id} failed {self.retries} times: {self._result(result)}")

    def alarms(self, ids: list[int]) -> dict[int, list[str]]:
        """Overload, overheating and voltage alarms of the servos, from their status (and, 2.0, their Hardware
        Error Status); servos without alarms are left out."""
        raised = {}
        for servo_id in ids:
            pinged = self.ping(servo_id)
            if pinged is None:
                raise BusError(f"servo {servo_id} stopped answering ({self.retries} pings)")
            error = pinged[1]
            if self.protocol == 2:
                error = self.read(servo_id, "hardware_error_status") if error & P2_ALERT else 0
            names = alarms(self.protocol, error)
            if names:
                raised[servo_id] = names
        return raised

    def sync_write(self, name: str, values: dict[int, int]) -> None:
        """One Sync Write of ``name`` to every servo in ``values`` (no reply is expected)."""
        f = self.table.field(name)
        group = self.sdk.GroupSyncWrite(self.port, self.packet, f.address, f.size)
        for servo_id, value in values.items():
            group.addParam(servo_id, list(int(value).to_bytes(f.size, "little", signed=value < 0)))
        for _ in range(self.retries):
            result = group.txPacket()
            if result == self.sdk.COMM_SUCCESS:
                return
        raise BusError(f"Sync Write of {name} failed {self.retries} times: {self._result(result)}")

    def set_torque(self, ids: list[int], enabled: bool) -> None:
        self.sync_write("torque_enable", dict.fromkeys(ids, int(enabled)))

    def read_state(self, ids: list[int]) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Present position (ticks), speed (rad/s, servo sense), load (fraction of the maximum torque for 1.0,
        current in A for 2.0) and temperature (°C) of every servo, in the order of ``ids``."""
        address, length = self.table.state_block
        for _ in range(self.retries):
            blocks, result = self._read_blocks(ids, address, length)
            if len(blocks) == len(ids):
                return self._decode_state(blocks, ids)
        missing = [i for i in ids if i not in blocks]
        raise BusError(
            f"reading the servos' state failed {self.retries} times ({self._result(result)}); "
            f"no valid answer from servos {missing}"
        )

    def _read_blocks(self, ids: list[int], address: int, length: int) -> tuple[dict[int, bytes], int]:
        """One Bulk Read (1.0) or Sync Read (2.0) of the same block of every servo."""
        if self.protocol == 2:
            group = self.sdk.GroupSyncRead(self.port, self.packet, address, length)
            for servo_id in ids:
                group.addParam(servo_id)
            result = group.txRxPacket()
            blocks = {i: bytes(group.data_dict[i][:length]) for i in ids if group.isAvailable(i, address, length)}
            return (blocks if result == self.sdk.COMM_SUCCESS else {}), result
        # Protocol 1.0: the SDK's own Bulk Read packets; its GroupBulkRead wrapper passes Protocol 2.0's arguments to
        # Protocol 1.0's bulkReadTx in dynamixel-sdk 3.8 and 4.x, so the group is assembled here.
        param = [byte for servo_id in ids for byte in (length, servo_id, address)]
        result = self.packet.bulkReadTx(self.port, param, len(param))
        blocks = {}
        if result == self.sdk.COMM_SUCCESS:
            for servo_id in ids:
                data, result, _error = self.packet.readRx(self.port, servo_id, length)
                if result != self.sdk.COMM_SUCCESS:
                    break
                blocks[servo_id] = bytes(data)
        return blocks, result

    def _decode_state(self, blocks: dict[int, bytes], ids: list[int]) -> tuple[np.ndarray, ...]:
        rows = []
        for servo_id in ids:
            block = blocks[servo_id]
            if self.protocol == 1:  # position 36, speed 38, load 40, voltage 42, temperature 43
                position = int.from_bytes(block[0:2], "little")
                speed_raw, load_raw = int.from_bytes(block[2:4], "little"), int.from_bytes(block[4:6], "little")
                speed = (speed_raw & 1023) * SPEED_UNIT_P1 * (-1 if speed_raw & 1024 else 1)
                load = (load_raw & 1023) / 1023 * (-1 if load_raw & 1024 else 1)
                temperature = block[7]
            else:  # current 126, velocity 128, position 132, …, temperature 146
                load = int.from_bytes(block[0:2], "little", signed=True) * CURRENT_UNIT_P2
                speed = int.from_bytes(block[2:6], "little", signed=True) * SPEED_UNIT_P2
                position = int.from_bytes(block[6:10], "little", signed=True)
                temperature = block[20]
            rows.append((position, speed, load, temperature))
        position, speed, load, temperature = (np.array(column) for column in zip(*rows, strict=True))
        return position, speed, load, temperature
