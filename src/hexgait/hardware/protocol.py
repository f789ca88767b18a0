"""Dynamixel Protocol 1.0 and 2.0 packets, byte for byte: framing, checksum and CRC-16, byte stuffing, error codes.

The driver talks through ROBOTIS's official SDK; this codec is the other end of the wire, for the bus emulator, and
is tested against the packets published in ROBOTIS's protocol documentation
(https://emanual.robotis.com/docs/en/dxl/protocol1/, https://emanual.robotis.com/docs/en/dxl/protocol2/).

Protocol 1.0: ``FF FF ID LEN INST|ERR PARAMS… CHECKSUM`` with LEN = len(PARAMS) + 2 and
CHECKSUM = ~(ID + LEN + INST + ΣPARAMS) & 0xFF.
Protocol 2.0: ``FF FF FD 00 ID LEN_L LEN_H INST [ERR] PARAMS… CRC_L CRC_H`` with LEN = bytes after it (instruction,
error, parameters after stuffing, CRC), a 0xFD stuffed after every ``FF FF FD`` in the instruction-to-parameters
field, and CRC-16 (polynomial 0x8005, initial value 0, not reflected) over everything before the CRC.
"""

from __future__ import annotations

from dataclasses import dataclass

BROADCAST = 0xFE
PING, READ, WRITE, REG_WRITE, ACTION, FACTORY_RESET, REBOOT, CLEAR, STATUS = (
    0x01,
    0x02,
    0x03,
    0x04,
    0x05,
    0x06,
    0x08,
    0x10,
    0x55,
)
SYNC_READ, SYNC_WRITE, BULK_READ, BULK_WRITE = 0x82, 0x83, 0x92, 0x93
_HEADER1 = b"\xff\xff"
_HEADER2 = b"\xff\xff\xfd\x00"
_FIELDS = {1: 4, 2: 7}  # bytes up to and including the length field


@dataclass(frozen=True)
class ErrorCodes:
    """How a protocol reports that an instruction was refused: Protocol 1.0 sets a bit of the status error byte,
    Protocol 2.0 puts an error number in it (bit 7, the alert, is the device's own)."""

    instruction: int  # undefined instruction, or Action without Reg Write
    checksum: int  # the instruction packet's checksum or CRC does not match
    length: int  # a write that does not cover whole items, or parameters of the wrong length
    access: int  # a write to a read-only, undefined or locked item; a read outside the table
    range: int  # a value outside the item's range
    limit: int  # a value outside a limit set in the control table (1.0: the goal outside CW/CCW Angle Limit)


# Protocol 1.0 has no length or access error: the e-Manual's Range Error ("the command is out of the range for use")
# covers them.
ERRORS = {
    1: ErrorCodes(instruction=0x40, checksum=0x10, length=0x08, access=0x08, range=0x08, limit=0x02),
    2: ErrorCodes(instruction=0x02, checksum=0x03, length=0x05, access=0x07, range=0x04, limit=0x06),
}

P2_RESULT_FAIL = 0x01  # Protocol 2.0: the instruction could not be carried out (Clear while moving)


@dataclass(frozen=True)
class Packet:
    """A decoded packet: its protocol (1 or 2), device ID, instruction (0x55 for a 2.0 status; None for a 1.0
    status, which has none), error byte (status packets), parameters, and whether its checksum or CRC failed (then
    every field is as received, unverified)."""

    protocol: int
    id: int
    instruction: int | None
    params: bytes
    error: int | None = None
    corrupt: bool = False


def checksum(body: bytes) -> int:
    """Protocol 1.0 checksum of ID, LEN, INST/ERR and parameters."""
    return ~sum(body) & 0xFF


def crc16(data: bytes) -> int:
    """Protocol 2.0 CRC-16 (polynomial 0x8005, MSB first, initial value 0)."""
    crc = 0
    for byte in data:
        crc ^= byte << 8
        for _ in range(8):
            crc = ((crc << 1) ^ 0x8005) if crc & 0x8000 else crc << 1
            crc &= 0xFFFF
    return crc


def stuff(field: bytes) -> bytes:
    """Protocol 2.0 byte stuffing: a 0xFD after every FF FF FD."""
    out = bytearray()
    for byte in field:
        out.append(byte)
        if len(out) >= 3 and out[-3:] == b"\xff\xff\xfd":
            out.append(0xFD)
    return bytes(out)


def unstuff(field: bytes) -> bytes:
    """Undo :func:`stuff`."""
    out = bytearray()
    i = 0
    while i < len(field):
        out.append(field[i])
        if len(out) >= 3 and out[-3:] == b"\xff\xff\xfd" and i + 1 < len(field) and field[i + 1] == 0xFD:
            i += 1  # drop the stuffed byte
        i += 1
    return bytes(out)


def encode(protocol: int, device: int, code: int, params: bytes = b"", status: bool = False) -> bytes:
    """An instruction packet (``code`` = instruction) or, with ``status``, a status packet (``code`` = error)."""
    if protocol == 1:
        body = bytes([device, len(params) + 2, code]) + params
        return _HEADER1 + body + bytes([checksum(body)])
    field = (bytes([STATUS, code]) if status else bytes([code])) + params
    field = stuff(field)
    length = len(field) + 2
    packet = _HEADER2 + bytes([device, length & 0xFF, length >> 8]) + field
    crc = crc16(packet)
    return packet + bytes([crc & 0xFF, crc >> 8])


def decode(protocol: int, buffer: bytearray, status: bool = False) -> tuple[Packet | None, int]:
    """Find the first packet in ``buffer``: (the packet or None, bytes consumed).

    Bytes before a header are skipped, and so is a header whose ID or length no packet can have — a stray 0xFF
    before ``FF FF`` — so that the packet after it is found, as the firmware resynchronises on the next header. An
    incomplete packet consumes only what precedes it (wait for the rest). A packet whose checksum or CRC fails is
    consumed whole and returned with ``corrupt`` set.
    """
    header = _HEADER1 if protocol == 1 else _HEADER2
    start = buffer.find(header)
    while start >= 0:
        if len(buffer) < start + _FIELDS[protocol]:
            return None, start
        total = _total_length(protocol, buffer[start : start + _FIELDS[protocol]], status)
        if total is None:
            start = buffer.find(header, start + 1)
            continue
        if len(buffer) < start + total:
            return None, start
        return _parse(protocol, bytes(buffer[start : start + total]), status), start + total
    return None, max(0, len(buffer) - len(header) + 1)


def _total_length(protocol: int, head: bytes | bytearray, status: bool) -> int | None:
    """Bytes in the packet that starts with ``head`` (header, ID, length), or None when no packet has its ID or
    length: 1.0 IDs 0-253 and 254 (broadcast; a status: 0-253), LEN >= 2; 2.0 IDs 0-252 and 254, LEN >= 3 (a
    status: >= 4)."""
    if protocol == 1:
        device, length = head[2], head[3]
        valid = device <= (0xFD if status else 0xFE) and length >= 2
        return 4 + length if valid else None
    device, length = head[4], head[5] | head[6] << 8
    valid = device not in (0xFD, 0xFF) and length >= 3 + status
    return 7 + length if valid else None


def _parse(protocol: int, packet: bytes, status: bool) -> Packet:
    if protocol == 1:
        body = packet[2:-1]
        corrupt = checksum(body) != packet[-1]
        device, code, params = body[0], body[2], body[3:]
        if status:
            return Packet(1, device, None, params, error=code, corrupt=corrupt)
        return Packet(1, device, code, params, corrupt=corrupt)
    corrupt = crc16(packet[:-2]) != (packet[-2] | packet[-1] << 8)
    device = packet[4]
    field = unstuff(packet[7:-2])
    if status and field[0] == STATUS:
        return Packet(2, device, STATUS, field[2:], error=field[1], corrupt=corrupt)
    return Packet(2, device, field[0], field[1:], corrupt=corrupt)
