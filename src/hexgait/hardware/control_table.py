"""The MX-106's control table, the subset hexgait uses, for firmware 1.0 (Protocol 1.0) and 2.0 (Protocol 2.0).

Addresses and sizes from ROBOTIS's MX-106 and MX-106(2.0) e-manual pages.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Field:
    """A control table item: address and size in bytes."""

    address: int
    size: int


@dataclass(frozen=True)
class ControlTable:
    """The items of one firmware, with the defaults of a servo fresh from the factory."""

    protocol: int
    model_number: int
    size: int
    fields: dict[str, Field]
    defaults: dict[str, int]
    state_block: tuple[int, int]  # (address, length) read back every tick: position, speed, load, temperature

    def field(self, name: str) -> Field:
        return self.fields[name]


MX106_P1 = ControlTable(
    protocol=1,
    model_number=320,
    size=74,
    fields={
        "model_number": Field(0, 2),
        "firmware": Field(2, 1),
        "id": Field(3, 1),
        "cw_angle_limit": Field(6, 2),
        "ccw_angle_limit": Field(8, 2),
        "temperature_limit": Field(11, 1),
        "max_torque": Field(14, 2),
        "status_return_level": Field(16, 1),
        "alarm_shutdown": Field(18, 1),
        "torque_enable": Field(24, 1),
        "p_gain": Field(28, 1),
        "goal_position": Field(30, 2),
        "moving_speed": Field(32, 2),
        "torque_limit": Field(34, 2),
        "present_position": Field(36, 2),
        "present_speed": Field(38, 2),
        "present_load": Field(40, 2),
        "present_voltage": Field(42, 1),
        "present_temperature": Field(43, 1),
        "moving": Field(46, 1),
    },
    defaults={
        "model_number": 320,
        "firmware": 40,
        "ccw_angle_limit": 4095,
        "temperature_limit": 80,
        "max_torque": 1023,
        "status_return_level": 2,
        "alarm_shutdown": 36,
        "p_gain": 32,
        "torque_limit": 1023,
        "present_voltage": 120,
        "present_temperature": 35,
        "goal_position": 2048,
        "present_position": 2048,
    },
    state_block=(36, 8),
)

MX106_P2 = ControlTable(
    protocol=2,
    model_number=321,
    size=147,
    fields={
        "model_number": Field(0, 2),
        "firmware": Field(6, 1),
        "id": Field(7, 1),
        "operating_mode": Field(11, 1),
        "temperature_limit": Field(31, 1),
        "max_position_limit": Field(48, 4),
        "min_position_limit": Field(52, 4),
        "shutdown": Field(63, 1),
        "torque_enable": Field(64, 1),
        "status_return_level": Field(68, 1),
        "hardware_error_status": Field(70, 1),
        "position_p_gain": Field(84, 2),
        "goal_position": Field(116, 4),
        "moving": Field(122, 1),
        "present_current": Field(126, 2),
        "present_velocity": Field(128, 4),
        "present_position": Field(132, 4),
        "present_input_voltage": Field(144, 2),
        "present_temperature": Field(146, 1),
    },
    defaults={
        "model_number": 321,
        "firmware": 45,
        "operating_mode": 3,
        "temperature_limit": 80,
        "max_position_limit": 4095,
        "shutdown": 52,
        "status_return_level": 2,
        "position_p_gain": 850,
        "present_input_voltage": 120,
        "present_temperature": 35,
        "goal_position": 2048,
        "present_position": 2048,
    },
    state_block=(126, 21),
)

TABLES = {1: MX106_P1, 2: MX106_P2}

# Alarm bits: Protocol 1.0 status error byte; Protocol 2.0 Hardware Error Status.
P1_OVERLOAD, P1_OVERHEAT, P1_VOLTAGE = 0x20, 0x04, 0x01
P2_ALERT = 0x80
P2_OVERLOAD, P2_OVERHEAT, P2_VOLTAGE = 0x20, 0x04, 0x01
SPEED_UNIT_P1 = 0.114 * 2 * 3.141592653589793 / 60  # rad/s per unit of Present Speed
SPEED_UNIT_P2 = 0.229 * 2 * 3.141592653589793 / 60  # rad/s per unit of Present Velocity
CURRENT_UNIT_P2 = 0.00336  # A per unit of Present Current


def alarms(protocol: int, bits: int) -> list[str]:
    """Names of the alarms set in a status error byte (1.0) or Hardware Error Status (2.0)."""
    table = {1: (P1_OVERLOAD, P1_OVERHEAT, P1_VOLTAGE), 2: (P2_OVERLOAD, P2_OVERHEAT, P2_VOLTAGE)}[protocol]
    return [name for name, bit in zip(("overload", "overheating", "input voltage"), table, strict=True) if bits & bit]
