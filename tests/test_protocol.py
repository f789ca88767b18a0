"""The packet codec against the example packets of ROBOTIS's Protocol 1.0 and 2.0 documentation."""

import pytest
from hypothesis import given
from hypothesis import strategies as st

from hexgait.hardware.protocol import (
    BULK_READ,
    PING,
    READ,
    SYNC_READ,
    SYNC_WRITE,
    WRITE,
    crc16,
    decode,
    encode,
    stuff,
    unstuff,
)


def h(text):
    return bytes.fromhex(text)


INSTRUCTIONS = [
    (1, 0x01, PING, "", "FF FF 01 02 01 FB"),
    (1, 0x01, READ, "2B 01", "FF FF 01 04 02 2B 01 CC"),
    (1, 0xFE, WRITE, "03 01", "FF FF FE 04 03 03 01 F6"),
    (
        1,
        0xFE,
        SYNC_WRITE,
        "1E 04 00 10 00 50 01 01 20 02 60 03",
        "FF FF FE 0E 83 1E 04 00 10 00 50 01 01 20 02 60 03 67",
    ),
    (1, 0xFE, BULK_READ, "00 02 01 1E 02 02 24", "FF FF FE 09 92 00 02 01 1E 02 02 24 1D"),
    (2, 0x01, PING, "", "FF FF FD 00 01 03 00 01 19 4E"),
    (2, 0xFE, PING, "", "FF FF FD 00 FE 03 00 01 31 42"),
    (2, 0x01, READ, "84 00 04 00", "FF FF FD 00 01 07 00 02 84 00 04 00 1D 15"),
    (2, 0x01, WRITE, "74 00 00 02 00 00", "FF FF FD 00 01 09 00 03 74 00 00 02 00 00 CA 89"),
    (2, 0xFE, SYNC_READ, "84 00 04 00 01 02", "FF FF FD 00 FE 09 00 82 84 00 04 00 01 02 CE FA"),
    (
        2,
        0xFE,
        SYNC_WRITE,
        "74 00 04 00 01 96 00 00 00 02 AA 00 00 00",
        "FF FF FD 00 FE 11 00 83 74 00 04 00 01 96 00 00 00 02 AA 00 00 00 82 87",
    ),
    (
        2,
        0xFE,
        BULK_READ,
        "01 90 00 02 00 02 92 00 01 00",
        "FF FF FD 00 FE 0D 00 92 01 90 00 02 00 02 92 00 01 00 1A 05",
    ),
]
STATUSES = [
    (1, 0x01, 0x00, "", "FF FF 01 02 00 FC"),
    (1, 0x01, 0x00, "20", "FF FF 01 03 00 20 DB"),
    (1, 0x01, 0x24, "", "FF FF 01 02 24 D8"),  # overload and overheating
    (1, 0x02, 0x00, "00 80", "FF FF 02 04 00 00 80 79"),
    (2, 0x01, 0x00, "06 04 26", "FF FF FD 00 01 07 00 55 00 06 04 26 65 5D"),
    (2, 0x02, 0x00, "06 04 26", "FF FF FD 00 02 07 00 55 00 06 04 26 6F 6D"),
    (2, 0x01, 0x00, "A6 00 00 00", "FF FF FD 00 01 08 00 55 00 A6 00 00 00 8C C0"),
    (2, 0x02, 0x00, "1F 08 00 00", "FF FF FD 00 02 08 00 55 00 1F 08 00 00 BA BE"),
    (2, 0x01, 0x00, "", "FF FF FD 00 01 04 00 55 00 A1 0C"),
]


@pytest.mark.parametrize(("protocol", "device", "instruction", "params", "published"), INSTRUCTIONS)
def test_instruction_packets_match_the_documentation(protocol, device, instruction, params, published):
    assert encode(protocol, device, instruction, h(params)) == h(published)
    packet, used = decode(protocol, bytearray(h(published)))
    assert (packet.id, packet.instruction, packet.params) == (device, instruction, h(params))
    assert (used, packet.corrupt) == (len(h(published)), False)


@pytest.mark.parametrize(("protocol", "device", "error", "params", "published"), STATUSES)
def test_status_packets_match_the_documentation(protocol, device, error, params, published):
    assert encode(protocol, device, error, h(params), status=True) == h(published)
    packet, _ = decode(protocol, bytearray(h(published)), status=True)
    assert (packet.id, packet.error, packet.params, packet.corrupt) == (device, error, h(params), False)


def test_byte_stuffing_is_applied_and_removed():
    assert stuff(h("FF FF FD 01")) == h("FF FF FD FD 01")
    raw = encode(2, 1, WRITE, h("FF FF FD 00"))
    assert h("FF FF FD FD") in raw[7:]
    packet, _ = decode(2, bytearray(raw))
    assert packet.params == h("FF FF FD 00")


@given(st.binary(max_size=40))
def test_stuffing_round_trips(data):
    assert unstuff(stuff(data)) == data


def test_corrupt_packets_are_reported_whole_with_their_fields_as_received():
    good = encode(2, 3, PING)
    bad = bytearray(good)
    bad[-1] ^= 0x01
    packet, used = decode(2, bytearray(bad))
    assert packet.corrupt and (packet.id, packet.instruction) == (3, PING) and used == len(bad)
    packet, used = decode(1, bytearray(h("FF FF 01 02 01 FA")))  # Ping's checksum is FB
    assert packet.corrupt and (packet.id, packet.instruction, used) == (1, PING, 6)
    assert crc16(b"") == 0


def test_garbage_and_incomplete_packets():
    good = encode(2, 3, PING)
    packet, used = decode(2, bytearray(b"\x00\x13" + good))
    assert packet.id == 3 and used == len(good) + 2
    assert decode(2, bytearray(good[:5])) == (None, 0)  # incomplete: wait for the rest
    assert decode(2, bytearray(b"\x13" + good[:9])) == (None, 1)  # only what precedes it is consumed
    assert decode(1, bytearray(h("00 01"))) == (None, 1)  # no header: keep a byte that may start one


@pytest.mark.parametrize(
    ("protocol", "stray", "published"),
    [
        (1, "FF", "FF FF 01 04 02 2B 01 CC"),  # FF FF FF 01 …: ID 0xFF is no packet's
        (1, "FF FF", "FF FF 01 02 01 FB"),  # FF FF FF FF 01 …: twice
        (2, "FF", "FF FF FD 00 01 07 00 02 84 00 04 00 1D 15"),
        (2, "FF FF FD 00 FD", "FF FF FD 00 01 03 00 01 19 4E"),  # ID 0xFD is no packet's
    ],
)
def test_a_stray_leading_header_byte_does_not_hide_the_next_packet(protocol, stray, published):
    packet, used = decode(protocol, bytearray(h(stray) + h(published)))
    assert not packet.corrupt and used == len(h(stray)) + len(h(published))
    assert encode(protocol, packet.id, packet.instruction, packet.params) == h(published)
