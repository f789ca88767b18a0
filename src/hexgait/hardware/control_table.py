"""The MX-106's control tables: firmware 1.0 (Protocol 1.0, model 320) and MX-106(2.0) (Protocol 2.0, model 321).

Every item of the e-Manual's EEPROM and RAM areas, with its address, size, access, initial value and valid range:
https://emanual.robotis.com/docs/en/dxl/mx/mx-106/ and https://emanual.robotis.com/docs/en/dxl/mx/mx-106-2/ (the
tables, and the description of each item for its range). Names are the e-Manual's data names in snake case, except
``firmware`` (Firmware Version), the name the driver reads it by.

Where the e-Manual gives no initial value ("-"), the value is the emulator's, as a servo at rest reads it at power-up:
firmware versions 40 (1.0) and 45 (2.0), the shaft at 2048 (the centre) with its goal there, 12.0 V, 35 °C. A range is
what a Write may set; for a read-only item, the values it can report.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

_INDIRECT_ADDRESS, _INDIRECT_DATA = "indirect_address_", "indirect_data_"


@dataclass(frozen=True)
class Item:
    """A control table item: address, size in bytes (little endian; two's complement where ``low`` < 0), access
    ("R" or "RW"), initial value (factory default in the EEPROM area, power-on value in RAM), the valid range
    [low, high] and, where the e-Manual lists them, the only values allowed (``choices``)."""

    name: str
    address: int
    size: int
    access: str
    initial: int
    low: int
    high: int
    eeprom: bool
    choices: tuple[int, ...] = ()

    @property
    def end(self) -> int:
        """The address after the item's last byte."""
        return self.address + self.size

    @property
    def writable(self) -> bool:
        return self.access == "RW"

    def valid(self, value: int) -> bool:
        """Whether a Write may set ``value``."""
        return value in self.choices if self.choices else self.low <= value <= self.high

    def encode(self, value: int) -> bytes:
        return int(value).to_bytes(self.size, "little", signed=self.low < 0)

    def decode(self, data: bytes | bytearray) -> int:
        return int.from_bytes(data, "little", signed=self.low < 0)


@dataclass(frozen=True)
class ControlTable:
    """The items of one firmware."""

    protocol: int
    model_number: int
    items: tuple[Item, ...]
    state_block: tuple[int, int]  # (address, length) read back every tick: position, speed, load, temperature

    @cached_property
    def size(self) -> int:
        """Bytes from address 0 to the end of the last item."""
        return max(item.end for item in self.items)

    def field(self, name: str) -> Item:
        return self._by_name[name]

    def covering(self, address: int) -> Item | None:
        """The item one of whose bytes is at ``address``; None for a reserved or out-of-table address."""
        return self._by_byte.get(address)

    def indirect_address(self, address: int) -> Item | None:
        """The Indirect Address item that redirects the Indirect Data byte at ``address``; None for other bytes."""
        return self._indirect.get(address)

    @cached_property
    def _by_name(self) -> dict[str, Item]:
        return {item.name: item for item in self.items}

    @cached_property
    def _by_byte(self) -> dict[int, Item]:
        return {address: item for item in self.items for address in range(item.address, item.end)}

    @cached_property
    def _indirect(self) -> dict[int, Item]:
        return {
            item.address: self.field(_INDIRECT_ADDRESS + item.name.removeprefix(_INDIRECT_DATA))
            for item in self.items
            if item.name.startswith(_INDIRECT_DATA)
        }


def _table(protocol: int, model: int, ram: int, rows: list[tuple], state_block: tuple[int, int]) -> ControlTable:
    """A table from rows (name, address, size, access, initial, low, high[, choices]); addresses below ``ram`` are
    the EEPROM area."""
    items = tuple(
        Item(name, address, size, access, initial, low, high, address < ram, *extra)
        for name, address, size, access, initial, low, high, *extra in rows
    )
    return ControlTable(protocol, model, items, state_block)


def _indirect(first: int, count: int, address_of_first: int, data_of_first: int) -> list[tuple]:
    """Indirect Address n (2 bytes, initially the address of Indirect Data n, RAM addresses 64-661 allowed) and
    Indirect Data n (1 byte) for n = first … first + count - 1."""
    rows: list[tuple] = []
    for k in range(count):
        data = data_of_first + k
        rows.append((f"{_INDIRECT_ADDRESS}{first + k}", address_of_first + 2 * k, 2, "RW", data, 64, 661))
        rows.append((f"{_INDIRECT_DATA}{first + k}", data, 1, "RW", 0, 0, 255))
    return rows


# Goal Position's range is the multi-turn one (-28,672 ~ 28,672); in Joint Mode the CW/CCW Angle Limits narrow it.
# Moving Speed is 0 ~ 2,047 in Wheel Mode, 0 ~ 1,023 otherwise.
MX106_P1 = _table(
    protocol=1,
    model=320,
    ram=24,
    rows=[
        ("model_number", 0, 2, "R", 320, 0, 65535),
        ("firmware", 2, 1, "R", 40, 0, 255),
        ("id", 3, 1, "RW", 1, 0, 253),
        ("baud_rate", 4, 1, "RW", 34, 0, 252),
        ("return_delay_time", 5, 1, "RW", 250, 0, 254),
        ("cw_angle_limit", 6, 2, "RW", 0, 0, 4095),
        ("ccw_angle_limit", 8, 2, "RW", 4095, 0, 4095),
        ("drive_mode", 10, 1, "RW", 0, 0, 3),
        ("temperature_limit", 11, 1, "RW", 80, 0, 100),
        ("min_voltage_limit", 12, 1, "RW", 60, 50, 160),
        ("max_voltage_limit", 13, 1, "RW", 160, 50, 160),
        ("max_torque", 14, 2, "RW", 1023, 0, 1023),
        ("status_return_level", 16, 1, "RW", 2, 0, 2),
        ("alarm_led", 17, 1, "RW", 36, 0, 127),
        ("shutdown", 18, 1, "RW", 36, 0, 127),
        ("multi_turn_offset", 20, 2, "RW", 0, -24576, 24576),
        ("resolution_divider", 22, 1, "RW", 1, 1, 4),
        ("torque_enable", 24, 1, "RW", 0, 0, 1),
        ("led", 25, 1, "RW", 0, 0, 1),
        ("d_gain", 26, 1, "RW", 0, 0, 254),
        ("i_gain", 27, 1, "RW", 0, 0, 254),
        ("p_gain", 28, 1, "RW", 32, 0, 254),
        ("goal_position", 30, 2, "RW", 2048, -28672, 28672),
        ("moving_speed", 32, 2, "RW", 0, 0, 2047),
        ("torque_limit", 34, 2, "RW", 1023, 0, 1023),
        ("present_position", 36, 2, "R", 2048, -28672, 28672),
        ("present_speed", 38, 2, "R", 0, 0, 2047),
        ("present_load", 40, 2, "R", 0, 0, 2047),
        ("present_voltage", 42, 1, "R", 120, 0, 255),
        ("present_temperature", 43, 1, "R", 35, 0, 255),
        ("registered", 44, 1, "R", 0, 0, 1),
        ("moving", 46, 1, "R", 0, 0, 1),
        ("lock", 47, 1, "RW", 0, 0, 1),
        ("punch", 48, 2, "RW", 0, 0, 1023),
        ("realtime_tick", 50, 2, "R", 0, 0, 32767),
        ("current", 68, 2, "RW", 2048, 0, 4095),  # 2,048 is no current flowing
        ("torque_ctrl_mode_enable", 70, 1, "RW", 0, 0, 1),
        ("goal_torque", 71, 2, "RW", 0, 0, 2047),
        ("goal_acceleration", 73, 1, "RW", 0, 0, 254),
    ],
    state_block=(36, 8),
)

# Goal Position's range is the extended one (-256 ~ 256 rev); in Position Control Mode the Min/Max Position Limits
# narrow it. Goal PWM, Goal Current, Goal Velocity and Profile Acceleration are bounded by their limits (36, 38, 44,
# 40) too.
MX106_P2 = _table(
    protocol=2,
    model=321,
    ram=64,
    rows=[
        ("model_number", 0, 2, "R", 321, 0, 65535),
        ("model_information", 2, 4, "R", 0, 0, 2**32 - 1),
        ("firmware", 6, 1, "R", 45, 0, 255),
        ("id", 7, 1, "RW", 1, 0, 252),
        ("baud_rate", 8, 1, "RW", 1, 0, 7),
        ("return_delay_time", 9, 1, "RW", 250, 0, 254),
        ("drive_mode", 10, 1, "RW", 0, 0, 7),
        ("operating_mode", 11, 1, "RW", 3, 0, 16, (0, 1, 3, 4, 5, 16)),
        ("secondary_id", 12, 1, "RW", 255, 0, 255),
        ("protocol_version", 13, 1, "RW", 2, 1, 2),
        ("homing_offset", 20, 4, "RW", 0, -1044479, 1044479),
        ("moving_threshold", 24, 4, "RW", 10, 0, 1023),
        ("temperature_limit", 31, 1, "RW", 80, 0, 100),
        ("max_voltage_limit", 32, 2, "RW", 160, 95, 160),
        ("min_voltage_limit", 34, 2, "RW", 95, 95, 160),
        ("pwm_limit", 36, 2, "RW", 885, 0, 885),
        ("current_limit", 38, 2, "RW", 2047, 0, 2047),
        ("acceleration_limit", 40, 4, "RW", 32767, 0, 32767),
        ("velocity_limit", 44, 4, "RW", 360, 0, 1023),
        ("max_position_limit", 48, 4, "RW", 4095, 0, 4095),
        ("min_position_limit", 52, 4, "RW", 0, 0, 4095),
        ("shutdown", 63, 1, "RW", 52, 0, 63),
        ("torque_enable", 64, 1, "RW", 0, 0, 1),
        ("led", 65, 1, "RW", 0, 0, 1),
        ("status_return_level", 68, 1, "RW", 2, 0, 2),
        ("registered_instruction", 69, 1, "R", 0, 0, 1),
        ("hardware_error_status", 70, 1, "R", 0, 0, 255),
        ("velocity_i_gain", 76, 2, "RW", 1920, 0, 16383),
        ("velocity_p_gain", 78, 2, "RW", 100, 0, 16383),
        ("position_d_gain", 80, 2, "RW", 0, 0, 16383),
        ("position_i_gain", 82, 2, "RW", 0, 0, 16383),
        ("position_p_gain", 84, 2, "RW", 850, 0, 16383),
        ("feedforward_2nd_gain", 88, 2, "RW", 0, 0, 16383),
        ("feedforward_1st_gain", 90, 2, "RW", 0, 0, 16383),
        ("bus_watchdog", 98, 1, "RW", 0, -1, 127),
        ("goal_pwm", 100, 2, "RW", 885, -885, 885),
        ("goal_current", 102, 2, "RW", 2047, -2047, 2047),
        ("goal_velocity", 104, 4, "RW", 0, -1023, 1023),
        ("profile_acceleration", 108, 4, "RW", 0, 0, 32767),
        ("profile_velocity", 112, 4, "RW", 0, 0, 32767),
        ("goal_position", 116, 4, "RW", 2048, -1048575, 1048575),
        ("realtime_tick", 120, 2, "R", 0, 0, 32767),
        ("moving", 122, 1, "R", 0, 0, 1),
        ("moving_status", 123, 1, "R", 0, 0, 255),
        ("present_pwm", 124, 2, "R", 0, -885, 885),
        ("present_current", 126, 2, "R", 0, -2047, 2047),
        ("present_velocity", 128, 4, "R", 0, -1023, 1023),
        ("present_position", 132, 4, "R", 2048, -(2**31), 2**31 - 1),
        ("velocity_trajectory", 136, 4, "R", 0, -1023, 1023),
        ("position_trajectory", 140, 4, "R", 2048, -(2**31), 2**31 - 1),
        ("present_input_voltage", 144, 2, "R", 120, 0, 65535),
        ("present_temperature", 146, 1, "R", 35, 0, 255),
        *_indirect(1, 28, 168, 224),
        *_indirect(29, 28, 578, 634),
    ],
    state_block=(126, 21),
)

TABLES = {1: MX106_P1, 2: MX106_P2}

# Alarm bits: Protocol 1.0 status error byte; Protocol 2.0 Hardware Error Status.
P1_OVERLOAD, P1_OVERHEAT, P1_VOLTAGE = 0x20, 0x04, 0x01
P2_ALERT = 0x80
P2_OVERLOAD, P2_OVERHEAT, P2_VOLTAGE = 0x20, 0x04, 0x01


def alarms(protocol: int, bits: int) -> list[str]:
    """Names of the alarms set in a status error byte (1.0) or Hardware Error Status (2.0)."""
    table = {1: (P1_OVERLOAD, P1_OVERHEAT, P1_VOLTAGE), 2: (P2_OVERLOAD, P2_OVERHEAT, P2_VOLTAGE)}[protocol]
    return [name for name, bit in zip(("overload", "overheating", "input voltage"), table, strict=True) if bits & bit]
