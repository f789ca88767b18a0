"""Where the robot's mass is, as point masses derived from the robot description."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hexgait.description import RobotDescription
from hexgait.kinematics.frames import leg_to_body
from hexgait.kinematics.geometry import LegGeometry
from hexgait.kinematics.leg import joint_positions


@dataclass(frozen=True, eq=False)
class MassModel:
    """Point masses of the robot: the body at its box centre, each servo on its joint axis, each link's
    structure at the link's midpoint.

    Attributes:
        body_mass: kg.
        body_center: body box centre in the body frame, shape (3,), m.
        servo_mass: one servo, kg.
        link_mass: structure of each link, shape (6, 4), kg.
    """

    body_mass: float
    body_center: np.ndarray
    servo_mass: float
    link_mass: np.ndarray

    @classmethod
    def from_robot(cls, robot: RobotDescription) -> MassModel:
        """The mass model of a robot description."""
        return cls(
            body_mass=robot.body.mass,
            body_center=np.array([0.0, 0.0, robot.body.height / 2.0]),
            servo_mass=robot.servo.mass,
            link_mass=np.array([leg.link_mass for leg in robot.legs]),
        )

    @property
    def total(self) -> float:
        """Total mass, kg."""
        return self.body_mass + float(self.link_mass.sum()) + self.link_mass.size * self.servo_mass


def center_of_mass(q: np.ndarray, geometry: LegGeometry, masses: MassModel) -> np.ndarray:
    """The robot's centre of mass in the body frame for joint angles ``q`` of shape (..., 6, 4) → (..., 3), m."""
    joints_leg = joint_positions(q, geometry)  # (..., 6, 5, 3): four joint axes and the foot
    legs = np.arange(len(geometry.names))[:, None]
    joints = leg_to_body(joints_leg, geometry, legs)
    servos = joints[..., :4, :].sum(axis=(-3, -2)) * masses.servo_mass
    midpoints = 0.5 * (joints[..., :4, :] + joints[..., 1:, :])
    links = np.einsum("lk,...lkd->...d", masses.link_mass, midpoints)
    return (masses.body_mass * masses.body_center + servos + links) / masses.total
