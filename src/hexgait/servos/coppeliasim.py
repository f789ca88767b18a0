"""``coppeliasim`` — the paper's servo: CoppeliaSim's joint controller with the paper's PID gains (Sec. 4.1).

Each dynamics step of 5 ms CoppeliaSim computes u = Kp e + Ki Σe + Kd Δe, divides it by the step to get a target
speed v*, clips v* to the speed limit and drives the joint toward v* with at most the torque limit. With the sum
over 5 ms steps written as a time integral, v* = (Kp/0.005) e + (Ki/0.005²) ∫e dt − Kd ω. A DC motor with K = 1,
R = 1/G and controller gains (G Kp/0.005, G Ki/0.005², G (1 + Kd)) drives its input u = v* exactly; its clamp at the
speed limit clips v*, and its torque G (clip(v*) − ω) is saturated at the torque limit. G, the stiffness of the
velocity loop, is chosen per joint so that the joint reaches its target speed within one 5 ms step, as
CoppeliaSim's constraint-based motor does, for the reflected rotor inertia plus the inertia of what it moves.
"""

from __future__ import annotations

from typing import ClassVar

from pydantic import Field

from hexgait.servos.base import DcMotor, Gains, ServoLaw

DYNAMICS_STEP = 0.005  # s: the step CoppeliaSim divides its PID output by


class CoppeliaSimGains(Gains):
    """``[servo_laws.coppeliasim]``: CoppeliaSim's PID gains (its convention: per 5 ms step)."""

    kp: float = Field(ge=0.0, le=1e3)
    ki: float = Field(ge=0.0, le=1e3)
    kd: float = Field(ge=0.0, le=1e3)


class CoppeliaSim(ServoLaw):
    name = "coppeliasim"
    description = "CoppeliaSim's joint controller with the paper's PID gains"
    integrator = "rk4"  # the stiff velocity loop (5 ms time constant) needs a high-order step, not a fine one
    default_timestep = 0.002
    max_timestep = 0.0025
    gains_schema: ClassVar[type[Gains]] = CoppeliaSimGains

    def motor(self, load_inertia: float) -> DcMotor:
        gain = velocity_loop_gain(self.servo.armature, load_inertia)
        g = self.gains
        return DcMotor(
            torque_constant=1.0,
            back_emf_constant=1.0,
            resistance=1.0 / gain,
            torque_limit=self.servo.torque_limit,
            kp=gain * g.kp / DYNAMICS_STEP,
            ki=gain * g.ki / DYNAMICS_STEP**2,
            kd=gain * (1.0 + g.kd),
            input_limit=self.servo.speed_limit,
        )


def velocity_loop_gain(armature: float, load_inertia: float) -> float:
    """G, N·m·s/rad: the joint (reflected rotor plus load, kg·m²) reaches its target speed in one 5 ms step."""
    return (armature + load_inertia) / DYNAMICS_STEP
