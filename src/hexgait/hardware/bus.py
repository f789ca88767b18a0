"""The servo bus, through ROBOTIS's official Dynamixel SDK: ping and scan, reads, torque, one Sync Write of every goal
per tick, and the state read back with Bulk Read (Protocol 1.0) or Sync Read (Protocol 2.0).

Every exchange is retried a bounded number of times; when the retries are spent, :class:`BusError` says which
exchange failed, with which servos, and what the SDK reported. A status packet is believed only when it is whole and
not a refusal: its data as long as asked for, and its error byte zero once the alarm bits are set aside (1.0:
overload, overheating, input voltage; 2.0: the alert bit), which are reported as alarms. A refused read carries no
data, so its value is never used.

The SDK's own failures are contained here. It indexes a status packet shorter than it expects — a late reply taken
for the answer to a later request — and raises ``IndexError``: that counts as a corrupt reply. A failing serial port
(an unplugged adapter, a vanished pty: ``OSError``, ``termios.error``) is a :class:`PortError`, not retried; the SDK
leaves its port marked busy after such an exception, and every exchange here clears that mark.
"""

from __future__ import annotations

import contextlib
import functools
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, TypeVar

import numpy as np

from hexgait.errors import FaultError, HexgaitError
from hexgait.hardware.firmware import GoalRange, firmware

try:  # pyserial's SerialException is an OSError; on POSIX its tcflush raises termios.error
    import termios

    _PORT_ERRORS: tuple[type[BaseException], ...] = (OSError, termios.error)
except ImportError:
    _PORT_ERRORS = (OSError,)

DEFAULT_BAUD = 1_000_000
BAUD_RANGE = (9600, 4_500_000)  # bps: the slowest and fastest rates of the MX series (e-Manual, Baud Rate)
DEFAULT_RETRIES = 3
_LATE_WAIT = 0.1  # s to wait after a scan in which some servos did not answer: a late reply may still be on its way
_SETTLE = 0.035  # s after a failed exchange: the SDK's own wait for a status packet (2 × its 16 ms latency timer + 2)
_T = TypeVar("_T")


class BusError(FaultError):
    """The bus failed after its retries, or a servo raised an alarm."""


class PortError(BusError):
    """The serial port itself failed (an unplugged adapter, a vanished pty): no exchange can be tried again."""


class ServoConfigurationError(HexgaitError):
    """A servo set up so that the walk cannot run as described (Status Return Level 0, a mode that ignores Goal
    Position, firmware limits narrower than the robot description's): refused before anything moves."""


@dataclass(frozen=True)
class ServoInfo:
    """What a ping and a read tell about a servo."""

    id: int
    model: int
    firmware: int
    position: int


@dataclass(frozen=True)
class ServoState:
    """The state of servos, in the order asked: ``position`` (ticks), ``speed`` (rad/s, servo sense), ``load`` (the
    firmware's unit: fraction of the maximum torque for 1.0, current in A for 2.0), ``temperature`` (°C), each of
    shape (n,); and ``alarms``, servo ID → the names of its alarms, for servos that report any."""

    position: np.ndarray
    speed: np.ndarray
    load: np.ndarray
    temperature: np.ndarray
    alarms: dict[int, list[str]]


@dataclass(frozen=True)
class _Reply:
    """One status packet as the SDK delivered it: its result code, error byte and data."""

    result: int
    error: int = 0
    data: bytes = b""


def exception_name(exc: BaseException) -> str:
    """``IndexError``, ``termios.error``: the type of an exception as a reader finds it."""
    kind = type(exc)
    return kind.__qualname__ if kind.__module__ == "builtins" else f"{kind.__module__}.{kind.__qualname__}"


def _sdk() -> Any:
    try:
        import dynamixel_sdk
    except ImportError:
        raise HexgaitError("the servo bus needs ROBOTIS's SDK: pip install 'hexgait[hardware]'") from None
    return dynamixel_sdk


class ServoBus:
    """An open port to a chain of MX-106 servos. ``late_replies`` counts the status packets that arrived after the
    SDK had stopped waiting for them (found waiting before an exchange), since the last :meth:`scan`.

    After an exchange that failed, the next one waits first as long as the SDK waits for a reply: a late answer to the
    failed one arrives meanwhile and is flushed (and counted) instead of passing for the answer to the next, which the
    SDK would take it for if it came from the same servo — it matches replies by ID alone and cuts their data to the
    length it asked for. Replies are therefore taken whole (:meth:`Firmware.status_rx`): one whose data is not as long
    as asked is a late reply to another request, refused and asked again."""

    def __init__(self, port: str, protocol: int = 1, baud: int = DEFAULT_BAUD, retries: int = DEFAULT_RETRIES) -> None:
        if not BAUD_RANGE[0] <= baud <= BAUD_RANGE[1]:
            raise HexgaitError(f"baud rate {baud}: a Dynamixel bus runs at {BAUD_RANGE[0]:,} to {BAUD_RANGE[1]:,} bps")
        self.firmware = firmware(protocol)
        self.sdk = _sdk()
        self.protocol, self.table, self.retries = protocol, self.firmware.table, retries
        self.late_replies = 0
        self._unsettled = False  # the last exchange failed: late bytes may still be on their way
        self.port = self.sdk.PortHandler(port)
        try:
            opened = self.port.openPort()
        except Exception as exc:  # pyserial raises for a missing device
            raise HexgaitError(f"cannot open port {port!r}: {exc}") from None
        if not opened or not self.port.setBaudRate(baud):
            raise HexgaitError(f"cannot open port {port!r} at {baud} baud")
        self.packet = self.sdk.PacketHandler(float(protocol))

    def close(self) -> None:
        """Close the port; a port that already failed closes without a word."""
        with contextlib.suppress(*_PORT_ERRORS):
            self.port.closePort()

    # --- one exchange -------------------------------------------------------------------------------------------

    def _exchange(self, run: Callable[[], _T], corrupt: _T) -> _T:
        """One SDK exchange; ``corrupt`` stands for its result when the SDK trips over a short reply, and a failing
        port raises :class:`PortError`."""
        try:
            if self._unsettled:
                time.sleep(_SETTLE)
                self._unsettled = False
            self.late_replies += bool(self.port.getBytesAvailable())  # a reply that came after the SDK gave up
            return run()
        except IndexError:  # the SDK indexed a reply shorter than it expects
            self._unsettled = True
            return corrupt
        except _PORT_ERRORS as exc:
            raise PortError(
                f"the serial port {self.port.getPortName()!r} failed: {exception_name(exc)}: {exc}"
            ) from exc
        finally:
            self.port.is_using = False  # an exception inside the SDK would leave the port busy for good

    def _accept(self, reply: _Reply, length: int) -> bool:
        """Whether ``reply`` is a valid answer of ``length`` data bytes; after one that is not, the next exchange
        waits for late bytes first."""
        refused = reply.error & ~self.firmware.alarm_bits
        valid = reply.result == self.sdk.COMM_SUCCESS and not refused and len(reply.data) == length
        self._unsettled |= not valid
        return valid

    def _describe(self, reply: _Reply, length: int) -> str:
        """Why ``reply`` is not a valid answer of ``length`` bytes."""
        if reply.result != self.sdk.COMM_SUCCESS:
            return self.packet.getTxRxResult(reply.result)
        refused = reply.error & ~self.firmware.alarm_bits
        if refused:
            return f"refused with status error 0x{refused:02X}: {self.packet.getRxPacketError(refused)}"
        return f"{len(reply.data)} data bytes for {length}: a late reply to an earlier request"

    # --- ping and scan ------------------------------------------------------------------------------------------

    def _ping_once(self, servo_id: int) -> _Reply:
        return _Reply(*self.firmware.ping_once(self.packet, self.port, servo_id))

    def ping(self, servo_id: int) -> int | None:
        """The status error byte of the servo's answer to Ping; None when it does not answer. A servo that answers
        with corrupt packets only raises :class:`BusError`."""
        failure = None
        for _ in range(self.retries):
            reply = self._exchange(lambda: self._ping_once(servo_id), _Reply(self.sdk.COMM_RX_CORRUPT))
            if self._accept(reply, 0):
                return reply.error
            if reply.result != self.sdk.COMM_RX_TIMEOUT:
                failure = reply
        if failure is not None:
            raise BusError(
                f"servo {servo_id} answers Ping with corrupt packets ({self._describe(failure, 0)}, {self.retries} "
                "tries): a damaged cable, noise on the line, a wrong baud rate or two servos with one ID"
            )
        return None

    def scan(self, ids: list[int]) -> dict[int, ServoInfo]:
        """The servos among ``ids`` that answer, with their model, firmware and position.

        A bus whose replies come later than the SDK waits for them is refused (:class:`BusError`), so that a slow
        bus is not mistaken for missing servos; so is one with corrupt replies. A servo that answers Ping but no Read
        is refused as at Status Return Level 0 (:class:`ServoConfigurationError`)."""
        self.late_replies = 0
        found = {}
        for servo_id in ids:
            if self.ping(servo_id) is None:
                continue
            model, firmware, position = (
                self.read(servo_id, n) for n in ("model_number", "firmware", "present_position")
            )
            found[servo_id] = ServoInfo(servo_id, model, firmware, position)
        if len(found) < len(ids):
            time.sleep(_LATE_WAIT)
            self._exchange(lambda: None, None)  # nothing is sent: what came in meanwhile is counted
        if self.late_replies:
            raise self._too_late()
        return found

    def _too_late(self) -> BusError:
        late = self.late_replies
        return BusError(
            f"the servos answer too late: {late} {'reply' if late == 1 else 'replies'} came after the SDK had "
            "stopped waiting: the bus is too slow to be scanned, let alone walked (a USB adapter's latency timer "
            "above 1 ms, a long Return Delay Time)"
        )

    # --- reads --------------------------------------------------------------------------------------------------

    def _read_once(self, servo_id: int, address: int, length: int) -> _Reply:
        result = self.packet.readTx(self.port, servo_id, address, length)
        if result != self.sdk.COMM_SUCCESS:
            return _Reply(result)
        return _Reply(*self.firmware.status_rx(self.sdk, self.packet, self.port, servo_id))

    def read(self, servo_id: int, name: str) -> int:
        """One control table item of one servo. :class:`BusError` when no valid answer comes in the retries;
        :class:`ServoConfigurationError` when the servo answers Ping but never Read (Status Return Level 0)."""
        item = self.table.field(name)
        late = self.late_replies
        for _ in range(self.retries):
            reply = self._exchange(
                lambda: self._read_once(servo_id, item.address, item.size), _Reply(self.sdk.COMM_RX_CORRUPT)
            )
            if self._accept(reply, item.size):
                return item.decode(reply.data)
        self._exchange(lambda: None, None)  # nothing is sent: a late answer to the last try is counted
        if self.late_replies > late:
            raise self._too_late()
        if reply.result == self.sdk.COMM_RX_TIMEOUT and self.ping(servo_id) is not None:
            level = self.table.field("status_return_level").address
            raise ServoConfigurationError(
                f"servo {servo_id} answers Ping but not Read: its Status Return Level (address {level}) is 0, "
                "under which a servo answers Ping only; the walk needs the answers to Read, Sync Read and Bulk Read: "
                "set it to 1 or 2 (Dynamixel Wizard)"
            )
        raise BusError(
            f"reading {name} of servo {servo_id} failed {self.retries} times: {self._describe(reply, item.size)}"
        )

    def _group_read_once(self, ids: list[int], address: int, length: int, wait: float | None) -> dict[int, _Reply]:
        """One Bulk Read (1.0) or Sync Read (2.0) of the same block of every servo: each one's reply, waited for
        ``wait`` s, or the SDK's own time if longer."""
        # The replies are taken one by one, which keeps each servo's error byte (GroupSyncRead would drop it).
        result = self.firmware.group_read_tx(self.sdk, self.packet, self.port, ids, address, length)
        if result != self.sdk.COMM_SUCCESS:
            return dict.fromkeys(ids, _Reply(result))
        if wait is not None:
            self.port.setPacketTimeoutMillis(max(self.port.packet_timeout, wait * 1000.0))
        replies = {}
        for servo_id in ids:
            replies[servo_id] = _Reply(*self.firmware.status_rx(self.sdk, self.packet, self.port, servo_id))
        return replies

    def _group_read(
        self, ids: list[int], address: int, length: int, what: str, partial: bool, wait: float | None = None
    ) -> dict[int, _Reply]:
        """The valid replies of a group read, the servos without one asked again up to the retries. Servos that never
        gave one raise :class:`BusError` — with ``partial``, only when not one servo did."""
        valid: dict[int, _Reply] = {}
        failure = _Reply(self.sdk.COMM_RX_TIMEOUT)
        for _ in range(self.retries):
            asked = [i for i in ids if i not in valid]
            replies = self._exchange(
                functools.partial(self._group_read_once, asked, address, length, wait),
                dict.fromkeys(asked, _Reply(self.sdk.COMM_RX_CORRUPT)),
            )
            for servo_id, reply in replies.items():
                if self._accept(reply, length):
                    valid[servo_id] = reply
                elif failure.result == self.sdk.COMM_RX_TIMEOUT:  # a more telling failure than a timeout is kept
                    failure = reply
            if len(valid) == len(ids):
                break
        missing = [i for i in ids if i not in valid]
        if missing and not (partial and valid):
            which = f"any of the {len(ids)} servos" if len(missing) == len(ids) else f"servos {missing}"
            raise BusError(
                f"{what} failed {self.retries} times ({self._describe(failure, length)}); no valid answer from {which}"
            )
        return {i: valid[i] for i in ids if i in valid}

    def read_items(
        self, ids: list[int], names: tuple[str, ...], partial: bool = False, wait: float | None = None
    ) -> dict[int, dict[str, int]]:
        """Control table items of every servo, in one group read of the block that spans them: servo ID → item name
        → value. With ``partial``, servos without a valid answer are left out (:class:`BusError` when none gave one);
        otherwise they raise :class:`BusError`. ``wait`` as for :meth:`read_state`."""
        items = [self.table.field(name) for name in names]
        address = min(item.address for item in items)
        length = max(item.end for item in items) - address
        replies = self._group_read(ids, address, length, f"reading {', '.join(names)}", partial, wait)
        return {
            servo_id: {
                item.name: item.decode(reply.data[item.address - address : item.end - address]) for item in items
            }
            for servo_id, reply in replies.items()
        }

    def torque(self, ids: list[int], wait: float | None = None) -> dict[int, bool]:
        """Torque Enable of the servos that answer (the others are left out; :class:`BusError` when none does);
        ``wait`` as for :meth:`read_state`."""
        rows = self.read_items(ids, ("torque_enable",), partial=True, wait=wait)
        return {servo_id: bool(row["torque_enable"]) for servo_id, row in rows.items()}

    def goal_ranges(self, ids: list[int]) -> dict[int, GoalRange]:
        """The Goal Positions each servo's firmware accepts now, from its mode and position limits (1.0: CW/CCW
        Angle Limit; 2.0: Operating Mode and Min/Max Position Limit). A goal outside them is refused by the servo —
        under a Sync Write, which has no reply, silently."""
        rows = self.read_items(ids, self.firmware.goal_limit_items)
        return {i: self.firmware.goal_range(row) for i, row in rows.items()}

    def read_state(self, ids: list[int], wait: float | None = None) -> ServoState:
        """Present position, speed, load and temperature of every servo, and the alarms their status packets
        report (2.0: the Hardware Error Status of a servo whose alert bit is set). ``wait``: s to wait for the
        replies, when longer than the SDK's own time (about 38 ms for 24 servos), so that a slow bus is measured
        as slow rather than taken for a silent one."""
        address, length = self.table.state_block
        replies = self._group_read(ids, address, length, "reading the servos' state", partial=False, wait=wait)
        rows = [self.firmware.decode_state(replies[i].data) for i in ids]
        raised = {
            i: self.firmware.alarms(replies[i].error, lambda i=i: self.read(i, "hardware_error_status"))
            for i in ids
            if replies[i].error & self.firmware.alarm_bits
        }
        return ServoState(
            np.array([r.position for r in rows]),
            np.array([r.speed for r in rows]),
            np.array([r.load for r in rows]),
            np.array([r.temperature for r in rows]),
            raised,
        )

    # --- writes -------------------------------------------------------------------------------------------------

    def sync_write(self, name: str, values: dict[int, int]) -> None:
        """One Sync Write of ``name`` to every servo in ``values`` (no reply is expected)."""
        item = self.table.field(name)
        group = self.sdk.GroupSyncWrite(self.port, self.packet, item.address, item.size)
        for servo_id, value in values.items():
            group.addParam(servo_id, list(item.encode(int(value))))
        for _ in range(self.retries):
            result = self._exchange(group.txPacket, self.sdk.COMM_TX_FAIL)
            if result == self.sdk.COMM_SUCCESS:
                return
            self._unsettled = True
        raise BusError(f"Sync Write of {name} failed {self.retries} times: {self.packet.getTxRxResult(result)}")

    def set_torque(self, ids: list[int], enabled: bool) -> None:
        self.sync_write("torque_enable", dict.fromkeys(ids, int(enabled)))
