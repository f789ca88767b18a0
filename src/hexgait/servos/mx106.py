"""``mx106`` — the real servo: an electrical model of the MX-106 driven like its firmware in voltage mode.

A DC motor whose torque–speed line passes through the datasheet's stall torque and no-load speed at its supply
voltage, driven by the firmware's position controller: v = Kp_v e clamped to the supply, with Kp_v from the
control table's P gain (K_P = P/8 PWM units per encoder tick, 885 units = full supply, 4096 ticks a turn; the
scaling is an estimate). In torque space that is kp = Kp_v K/R and a back-EMF damping K²/R. There is no integral
action. The output is saturated at the description's torque limit.
"""

from __future__ import annotations

import math
from typing import ClassVar

from pydantic import Field

from hexgait import mx106
from hexgait.description import Servo
from hexgait.servos.base import DcMotor, Gains, ServoLaw


class Mx106Gains(Gains):
    """``[servo_laws.mx106]``: the firmware's Position P Gain, in control table units."""

    p_gain: float = Field(gt=0.0, le=16383)


class Mx106(ServoLaw):
    name = "mx106"
    description = "the MX-106's firmware position controller in voltage mode"
    integrator = "implicitfast"
    default_timestep = 0.0025
    max_timestep = 0.005
    gains_schema: ClassVar[type[Gains]] = Mx106Gains

    def motor(self, load_inertia: float) -> DcMotor:
        servo = self.servo
        back_emf = servo.back_emf_constant
        resistance = back_emf * servo.voltage / servo.stall_torque  # the datasheet torque–speed line
        return DcMotor(
            torque_constant=back_emf,
            back_emf_constant=back_emf,
            resistance=resistance,
            torque_limit=servo.torque_limit,
            kp=firmware_voltage_gain(servo, self.gains.p_gain) * back_emf / resistance,
            ki=0.0,
            kd=back_emf**2 / resistance,
            input_limit=servo.voltage,
        )


def firmware_voltage_gain(servo: Servo, p_gain: float) -> float:
    """Kp_v of the MX-106 firmware, V/rad: K_P = P/8 PWM units per encoder tick."""
    per_tick = p_gain / mx106.P_GAIN_DIVISOR / mx106.PWM_FULL_SCALE * servo.voltage
    return per_tick * mx106.TICKS_PER_TURN / (2.0 * math.pi)
