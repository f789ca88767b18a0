"""Leg kinematics: body ↔ leg frames (Eq. 1), closed-form inverse kinematics (Eqs. 2–13), forward kinematics.

Every function is vectorised with NumPy over any batch of points and legs: ``points`` has shape (..., 3) and
``legs`` (leg indices in :data:`hexgait.LEG_NAMES` order) broadcasts against ``points.shape[:-1]``.
"""

from hexgait.kinematics.frames import (
    body_to_leg,
    body_vectors_to_leg,
    leg_to_body,
    leg_transforms,
    leg_vectors_to_body,
)
from hexgait.kinematics.geometry import LegGeometry
from hexgait.kinematics.leg import (
    KNEE_DOWN,
    KNEE_UP,
    forward_kinematics,
    inverse_kinematics,
    joint_positions,
)
from hexgait.kinematics.mass import MassModel, center_of_mass

__all__ = [
    "KNEE_DOWN",
    "KNEE_UP",
    "LegGeometry",
    "MassModel",
    "body_to_leg",
    "body_vectors_to_leg",
    "center_of_mass",
    "forward_kinematics",
    "inverse_kinematics",
    "joint_positions",
    "leg_to_body",
    "leg_transforms",
    "leg_vectors_to_body",
]
