"""The Dynamixel MX-106's units and scales, from ROBOTIS's e-Manual (MX-106 and MX-106(2.0) control tables): the one
place the servo law, the bus driver, the joint–servo map and the emulator take them from."""

from __future__ import annotations

import math

TICKS_PER_TURN = 4096
"""Encoder resolution: Present/Goal Position units per turn (0.088° per tick)."""

TICKS_PER_RAD = TICKS_PER_TURN / (2.0 * math.pi)

RPM = 2.0 * math.pi / 60.0  # rad/s per rpm

SPEED_UNIT_P1_RPM = 0.114
"""Protocol 1.0 Present Speed and Moving Speed: rpm per unit (10 bits and a direction bit)."""

SPEED_UNIT_P2_RPM = 0.229
"""Protocol 2.0 Present Velocity and Profile Velocity: rpm per unit."""

SPEED_UNIT_P1 = SPEED_UNIT_P1_RPM * RPM  # rad/s per unit
SPEED_UNIT_P2 = SPEED_UNIT_P2_RPM * RPM  # rad/s per unit

CURRENT_UNIT_P2 = 0.00336
"""Protocol 2.0 Present Current: A per unit."""

LOAD_FULL_SCALE_P1 = 1023
"""Protocol 1.0 Present Load: units at the maximum torque (10 bits and a direction bit)."""

PWM_FULL_SCALE = 885
"""PWM units at the full supply voltage (2.0's PWM Limit; the firmware's internal scale in both)."""

P_GAIN_DIVISOR = 8
"""The firmware's position controller: K_P = P gain / 8 PWM units per tick of error."""


def ticks_per_second(rpm: float) -> float:
    """A shaft speed in rpm as encoder ticks per second."""
    return rpm / 60.0 * TICKS_PER_TURN
