"""What every servo law gives: the DC motor and controller of one joint, and the electrical power it draws."""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
from pydantic import BaseModel, ConfigDict, ValidationError

from hexgait.description import RobotDescription, Servo
from hexgait.errors import RobotDescriptionError


@dataclass(frozen=True)
class DcMotor:
    """A position-commanded DC motor with its controller, as MuJoCo's ``dcmotor`` actuator models it.

    The controller drives the motor's input ("voltage") u = kp e + ki ∫e dt − kd ω from the position error e,
    clamped to ±``input_limit``; the motor turns u into torque (K_t / R)(u − K_e ω), saturated at ±``torque_limit``.

    Attributes:
        torque_constant, back_emf_constant: K_t (N·m per input unit), K_e (input units per rad/s).
        resistance: R, input units per unit of current.
        torque_limit: N·m.
        kp, ki, kd: controller gains, input units per rad, per rad·s, per rad/s.
        input_limit: the clamp on the controller's output, input units.
    """

    torque_constant: float
    back_emf_constant: float
    resistance: float
    torque_limit: float
    kp: float
    ki: float
    kd: float
    input_limit: float


class Gains(BaseModel):
    """A law's table of the robot file: unknown keys and non-finite values are refused."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


class ServoLaw(ABC):
    """One servo law. Subclasses name themselves, give the physics step their dynamics need by default, the schema
    of their gains, and the motor of one joint."""

    name: ClassVar[str]
    description: ClassVar[str]
    integrator: ClassVar[str]  # MuJoCo's integrator for this law's dynamics: "euler", "rk4" or "implicitfast"
    default_timestep: ClassVar[float]  # s: the coarsest step within 2 % of the converged reference (docs/physics.md)
    max_timestep: ClassVar[float]  # s: beyond it the convergence study finds the metrics off by about 10 % or more
    gains_schema: ClassVar[type[Gains]]

    def __init__(self, robot: RobotDescription) -> None:
        self.servo: Servo = robot.servo
        self.gains: Any = self._gains(robot)

    def _gains(self, robot: RobotDescription) -> Gains:
        where = f"{robot.source}: servo_laws.{self.name}" if robot.source else f"servo_laws.{self.name}"
        if self.name not in robot.servo_laws:
            raise RobotDescriptionError(f"{where}: the robot file has no [servo_laws.{self.name}] table")
        try:
            return self.gains_schema.model_validate(robot.servo_laws[self.name])
        except ValidationError as exc:
            problem = exc.errors(include_url=False)[0]
            key = ".".join(str(part) for part in problem["loc"])
            value = f" = {problem['input']!r}" if problem["type"] != "missing" else ""
            raise RobotDescriptionError(f"{where}.{key}{value}: {problem['msg']}") from None

    @abstractmethod
    def motor(self, load_inertia: float) -> DcMotor:
        """The motor of a joint that moves ``load_inertia`` (kg·m², rotor excluded) by itself."""


def electrical_power(torque: np.ndarray, speed: np.ndarray, servo: Servo) -> np.ndarray:
    """Electrical power drawn by servos producing ``torque`` (N·m) at ``speed`` (rad/s), W; negative = regenerating.

    From the datasheet: Kt = stall torque / stall current and R = supply / stall current at the output shaft,
    Ke = supply / no-load speed; I = τ / Kt and P = I² R + Ke I ω.
    """
    current = torque / servo.torque_constant
    return current**2 * servo.resistance + servo.back_emf_constant * current * speed
