"""Dynamixel Protocol 1.0 and 2.0 packets, byte for byte: framing, checksum and CRC-16, byte stuffing.

The driver talks through ROBOTIS's official SDK; this codec is the other end of the wire, for the bus emulator, and
is tested against the packets published in ROBOTIS's protocol documentation.

Protocol 1.0: ``FF FF ID LEN INST|ERR PARAMS… CHECKSUM`` with LEN = len(PARAMS) + 2 and
CHECKSUM = ~(ID + LEN + INST + ΣPARAMS) & 0xFF.
Protocol 2.0: ``FF FF FD 00 ID LEN_L LEN_H INST [ERR] PARAMS… CRC_L CRC_H`` with LEN = bytes after it (instruction,
error, parameters after stuffing, CRC), a 0xFD stuffed after every ``FF FF FD`` in the instruction-to-parameters
field, and CRC-16 (polynomial 0x8005, initial value 0, not reflected) over everything before the CRC.
"""

from __future__ import annotations

from dataclasses import dataclass

BROADCAST = 0xFE
PING, READ, WRITE, REG_WRITE, ACTION, STATUS, SYNC_READ, SYNC_WRITE, BULK_READ = (
    0x01,
    0x02,
    0x03,
    0x04,
    0x05,
    0x55,
    0x82,
    0x83,
    0x92,
)
_HEADER1 = b"\xff\xff"
_HEADER2 = b"\xff\xff\xfd\x00"


@dataclass(frozen=True)
class Packet:
    """A decoded packet: its protocol (1 or 2), device ID, instruction (0x55 for a 2.0 status; None for a 1.0
    status, which has none), error byte (status packets), and parameters."""

    protocol: int
    id: int
    instruction: int | None
    params: bytes
    error: int | None = None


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


def decode(protocol: int, buffer: bytearray, status: bool = False) -> tuple[Packet | None, int, bool]:
    """Find the first packet in ``buffer``: (packet or None, bytes consumed, whether it was corrupt).

    Leading garbage is skipped; an incomplete packet consumes nothing; a packet whose checksum or CRC fails is
    consumed and reported corrupt.
    """
    header = _HEADER1 if protocol == 1 else _HEADER2
    start = buffer.find(header)
    if start < 0:
        return None, max(0, len(buffer) - len(header) + 1), False
    if protocol == 1:
        if len(buffer) < start + 4:
            return None, start, False
        length = buffer[start + 3]
        end = start + 4 + length
        if len(buffer) < end:
            return None, start, False
        body = bytes(buffer[start + 2 : end - 1])
        if checksum(body) != buffer[end - 1] or length < 2:
            return None, end, True
        device, code, params = body[0], body[2], body[3:]
        if status:
            return Packet(1, device, None, params, error=code), end, False
        return Packet(1, device, code, params), end, False
    if len(buffer) < start + 7:
        return None, start, False
    length = buffer[start + 5] | buffer[start + 6] << 8
    end = start + 7 + length
    if len(buffer) < end:
        return None, start, False
    packet = bytes(buffer[start:end])
    if length < 3 or crc16(packet[:-2]) != (packet[-2] | packet[-1] << 8):
        return None, end, True
    device = packet[4]
    field = unstuff(packet[7:-2])
    if field[0] == STATUS:
        return Packet(2, device, STATUS, field[2:], error=field[1]), end, False
    return Packet(2, device, field[0], field[1:]), end, False
