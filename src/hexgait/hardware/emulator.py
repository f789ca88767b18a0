"""A software chain of MX-106 servos behind a pseudo-terminal, speaking Protocol 1.0 or 2.0 byte for byte.

The official SDK (and `hexgait hw walk --port`) opens the pty's device path exactly as it would a USB adapter.
Each servo keeps the control-table subset of :mod:`hexgait.hardware.control_table` and, with torque on, moves its
present position toward its goal at no more than its speed limit (45 rpm). Instructions: Ping (also broadcast),
Read, Write, Sync Write, Sync Read (2.0), Bulk Read. Faults on demand: servos that never answer, every N-th status
packet corrupted, replies delayed, the whole bus going silent after some time, a servo raising an overload alarm
after some time.
"""

from __future__ import annotations

import os
import select
import threading
import time
import tty
from dataclasses import dataclass, field

from hexgait.hardware.control_table import P1_OVERLOAD, P2_ALERT, P2_OVERLOAD, TABLES, ControlTable
from hexgait.hardware.protocol import (
    BROADCAST,
    BULK_READ,
    PING,
    READ,
    SYNC_READ,
    SYNC_WRITE,
    WRITE,
    Packet,
    decode,
    encode,
)

MAX_SPEED_TICKS = 45.0 / 60.0 * 4096  # ticks/s at 45 rpm
_ERR_INSTRUCTION_P1, _ERR_INSTRUCTION_P2, _ERR_ACCESS_P2 = 0x40, 0x02, 0x07


@dataclass
class Faults:
    """What goes wrong on the emulated bus.

    Attributes:
        missing: IDs of servos that never answer (and ignore writes).
        corrupt_every: corrupt one byte of every N-th status packet (0: never).
        corrupt_after: corrupt every status packet from this many seconds after the first packet (None: never).
        delay: seconds before each reply.
        silent_after: the whole bus stops answering this many seconds after the first packet (None: never).
        overload: servo ID → seconds after the first packet when it raises an overload alarm.
    """

    missing: set[int] = field(default_factory=set)
    corrupt_every: int = 0
    corrupt_after: float | None = None
    delay: float = 0.0
    silent_after: float | None = None
    overload: dict[int, float] = field(default_factory=dict)


class EmulatedServo:
    """One MX-106: a control table and a shaft that moves toward its goal."""

    def __init__(self, servo_id: int, table: ControlTable) -> None:
        self.table = table
        self.memory = bytearray(table.size)
        for name, value in table.defaults.items():
            self.set(name, value)
        self.set("id", servo_id)
        self.position = float(self.get("present_position"))
        self.overloaded = False
        self._updated = time.monotonic()

    @property
    def id(self) -> int:
        return self.get("id")

    def get(self, name: str) -> int:
        f = self.table.field(name)
        return int.from_bytes(self.memory[f.address : f.address + f.size], "little")

    def set(self, name: str, value: int) -> None:
        f = self.table.field(name)
        self.memory[f.address : f.address + f.size] = int(value).to_bytes(f.size, "little", signed=value < 0)

    def read(self, address: int, length: int) -> bytes | None:
        self.update()
        if address + length > len(self.memory):
            return None
        return bytes(self.memory[address : address + length])

    def write(self, address: int, data: bytes) -> bool:
        self.update()
        if address + len(data) > len(self.memory):
            return False
        self.memory[address : address + len(data)] = data
        return True

    def update(self) -> None:
        """Move the shaft toward the goal since the last update, at no more than 45 rpm."""
        now = time.monotonic()
        dt, self._updated = now - self._updated, now
        speed = 0.0
        if self.get("torque_enable"):
            error = self.get("goal_position") - self.position
            step = max(-MAX_SPEED_TICKS * dt, min(MAX_SPEED_TICKS * dt, error))
            self.position += step
            speed = step / dt if dt > 0 else 0.0
        self.set("present_position", round(self.position))
        self.set("moving", int(abs(speed) > 1.0))
        if self.table.protocol == 1:
            units = min(1023, round(abs(speed) / (0.114 / 60 * 4096)))
            self.set("present_speed", units | (1024 if speed < 0 else 0))
        else:
            self.set("present_velocity", round(speed / (0.229 / 60 * 4096)))


class BusEmulator:
    """A chain of emulated servos serving one pty until :meth:`stop`. ``device`` is the path to open."""

    def __init__(self, ids: list[int], protocol: int = 1, faults: Faults | None = None) -> None:
        if protocol not in TABLES:
            raise ValueError(f"protocol {protocol}: must be 1 or 2")
        self.protocol = protocol
        self.faults = faults or Faults()
        self.servos = {i: EmulatedServo(i, TABLES[protocol]) for i in sorted(ids)}
        self.goal_log: list[tuple[float, dict[int, int]]] = []  # every Sync Write of goal positions
        self._master, self._slave = os.openpty()
        tty.setraw(self._slave)  # bytes pass untouched: no echo, no line discipline
        self.device = os.ttyname(self._slave)
        self._buffer = bytearray()
        self._first_packet: float | None = None
        self._status_count = 0
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._serve, name="dynamixel-emulator", daemon=True)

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
            readable, _, _ = select.select([self._master], [], [], 0.05)
            if not readable:
                continue
            try:
                self._buffer += os.read(self._master, 4096)
            except OSError:
                return
            while True:
                packet, used, _corrupt = decode(self.protocol, self._buffer)
                del self._buffer[:used]
                if packet is None:
                    if used == 0:
                        break
                    continue
                self._handle(packet)

    def _elapsed(self) -> float:
        now = time.monotonic()
        if self._first_packet is None:
            self._first_packet = now
        return now - self._first_packet

    def _handle(self, packet: Packet) -> None:
        elapsed = self._elapsed()
        silent = self.faults.silent_after is not None and elapsed >= self.faults.silent_after
        for servo_id, after in self.faults.overload.items():
            if elapsed >= after and servo_id in self.servos:
                self._raise_overload(self.servos[servo_id])
        replies = self._execute(packet)
        if silent or not replies:
            return
        if self.faults.delay:
            time.sleep(self.faults.delay)
        damaged = self.faults.corrupt_after is not None and elapsed >= self.faults.corrupt_after
        for reply in replies:
            self._status_count += 1
            if damaged or (self.faults.corrupt_every and self._status_count % self.faults.corrupt_every == 0):
                reply = bytearray(reply)
                reply[-1] ^= 0x5A  # the checksum or CRC no longer matches
            os.write(self._master, bytes(reply))

    def _raise_overload(self, servo: EmulatedServo) -> None:
        if self.protocol == 2:
            servo.set("hardware_error_status", servo.get("hardware_error_status") | P2_OVERLOAD)
        servo.set("torque_enable", 0)  # the firmware's shutdown on overload
        servo.overloaded = True

    def _present(self, servo_id: int) -> EmulatedServo | None:
        return None if servo_id in self.faults.missing else self.servos.get(servo_id)

    def _status(self, servo: EmulatedServo, params: bytes = b"", error: int = 0) -> bytes:
        if servo.overloaded:
            error |= P1_OVERLOAD if self.protocol == 1 else P2_ALERT
        return encode(self.protocol, servo.id, error, params, status=True)

    def _execute(self, p: Packet) -> list[bytes]:
        code, params, target = p.instruction, p.params, p.id
        if code == PING:
            ids = sorted(self.servos) if target == BROADCAST else [target]
            servos = [s for s in (self._present(i) for i in ids) if s is not None]
            if self.protocol == 1:
                return [self._status(s) for s in servos]
            return [
                self._status(s, s.get("model_number").to_bytes(2, "little") + bytes([s.get("firmware")]))
                for s in servos
            ]
        if code == SYNC_WRITE:
            self._sync_write(params)
            return []
        if code == SYNC_READ and self.protocol == 2:
            address, length = int.from_bytes(params[0:2], "little"), int.from_bytes(params[2:4], "little")
            return [self._read_reply(s, address, length) for s in self._listed(params[4:])]
        if code == BULK_READ:
            return self._bulk_read(params)
        servo = self._present(target)
        if servo is None:
            return []  # a broadcast Read or Write, or an absent ID: no status packet
        if code == READ:
            address, length = (
                (params[0], params[1])
                if self.protocol == 1
                else (int.from_bytes(params[0:2], "little"), int.from_bytes(params[2:4], "little"))
            )
            return [self._read_reply(servo, address, length)]
        if code == WRITE:
            offset = 1 if self.protocol == 1 else 2
            ok = servo.write(int.from_bytes(params[:offset], "little"), params[offset:])
            return [self._status(servo, error=0 if ok else self._access_error())]
        return [self._status(servo, error=_ERR_INSTRUCTION_P1 if self.protocol == 1 else _ERR_INSTRUCTION_P2)]

    def _access_error(self) -> int:
        return 0x08 if self.protocol == 1 else _ERR_ACCESS_P2  # range error / access error

    def _read_reply(self, servo: EmulatedServo, address: int, length: int) -> bytes:
        data = servo.read(address, length)
        if data is None:
            return self._status(servo, error=self._access_error())
        return self._status(servo, data)

    def _listed(self, ids: bytes) -> list[EmulatedServo]:
        return [s for s in (self._present(i) for i in ids) if s is not None]

    def _sync_write(self, params: bytes) -> None:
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
            servo = self._present(servo_id)
            if servo is not None:
                servo.write(address, data)
            if address == TABLES[self.protocol].field("goal_position").address:
                goals[servo_id] = int.from_bytes(data, "little")
        if goals:
            self.goal_log.append((time.monotonic(), goals))

    def _bulk_read(self, params: bytes) -> list[bytes]:
        replies = []
        if self.protocol == 1:  # 0x00, then (length, id, address) triples
            for start in range(1, len(params), 3):
                length, servo_id, address = params[start : start + 3]
                servo = self._present(servo_id)
                if servo is not None:
                    replies.append(self._read_reply(servo, address, length))
        else:  # (id, address, length) with 2-byte address and length
            for start in range(0, len(params), 5):
                servo_id = params[start]
                address = int.from_bytes(params[start + 1 : start + 3], "little")
                length = int.from_bytes(params[start + 3 : start + 5], "little")
                servo = self._present(servo_id)
                if servo is not None:
                    replies.append(self._read_reply(servo, address, length))
        return replies
