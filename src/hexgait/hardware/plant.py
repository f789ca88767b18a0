"""A body behind the emulated bus: the emulated servos' shafts are its joints.

A :class:`Plant` is 24 joints in :data:`~hexgait.description.JOINTS` order, in SI units — the simulated robot of
:class:`hexgait.physics.realtime.RealTimeRobot`, which the emulator never imports (the command line joins the two).
A :class:`Body` addresses the plant's joints by servo ID in the servos' own units, through the robot description's
servo map (:class:`~hexgait.hardware.mapping.ServoMap`) and its servo's datasheet.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

from hexgait.description import RobotDescription, Servo
from hexgait.hardware.mapping import ServoMap
from hexgait.mx106 import TICKS_PER_RAD


class Plant(Protocol):
    """What the servos drive: joints commanded and read at any moment (see
    :class:`~hexgait.physics.realtime.RealTimeRobot`); ``failure`` says why it stopped, if it did."""

    failure: str | None

    def command(self, joint: int, goal: float, speed: float, torque: float) -> None:
        """Drive ``joint`` toward ``goal`` (rad) at most at ``speed`` (rad/s; inf: at once) with at most ``torque``
        (N·m; 0: limp)."""

    def state(self, joint: int) -> tuple[float, float, float]:
        """The angle (rad), speed (rad/s) and torque (N·m) of ``joint``."""


@dataclass(frozen=True)
class ShaftState:
    """Where a servo's shaft is: position (ticks, fractional), speed (ticks/s) and torque (N·m), in the servo's
    sense of rotation."""

    position: float
    speed: float
    torque: float


class ServoJoint:
    """One servo's joint of a plant, in the servo's units; ``servo`` is its datasheet."""

    def __init__(self, plant: Plant, servos: ServoMap, joint: int, servo: Servo) -> None:
        self.plant, self.servos, self.joint, self.servo = plant, servos, joint, servo
        self._direction = int(servos.directions[joint])

    def drive(self, goal: float, speed: float, torque: float) -> None:
        """Toward ``goal`` ticks at most at ``speed`` ticks/s (inf: at once) with at most ``torque`` N·m."""
        self.plant.command(self.joint, self.servos.angle(self.joint, goal), speed / TICKS_PER_RAD, torque)

    def read(self) -> ShaftState:
        q, omega, tau = self.plant.state(self.joint)
        direction = self._direction
        return ShaftState(self.servos.reading(self.joint, q), direction * omega * TICKS_PER_RAD, direction * tau)


class Body:
    """The plant behind the bus, its joints by servo ID (the description's ``servo_ids``)."""

    def __init__(self, robot: RobotDescription, plant: Plant) -> None:
        self.plant = plant
        servos = ServoMap.from_robot(robot)
        self.joints = {
            int(servo_id): ServoJoint(plant, servos, k, robot.servo) for k, servo_id in enumerate(servos.ids)
        }

    @property
    def failure(self) -> str | None:
        return self.plant.failure
