"""The servo laws `--servo` knows: a new law is one module and one line here."""

from __future__ import annotations

from hexgait.description import RobotDescription
from hexgait.errors import UnknownNameError
from hexgait.servos.base import ServoLaw
from hexgait.servos.coppeliasim import CoppeliaSim
from hexgait.servos.mx106 import Mx106

SERVO_LAWS: dict[str, type[ServoLaw]] = {law.name: law for law in (CoppeliaSim, Mx106)}


def servo_law_class(name: str) -> type[ServoLaw]:
    """The law of that name; an unknown name raises with the available ones."""
    if name not in SERVO_LAWS:
        raise UnknownNameError("servo model", name, SERVO_LAWS)
    return SERVO_LAWS[name]


def servo_law(name: str, robot: RobotDescription) -> ServoLaw:
    """The law of that name for the robot, with its gains from the robot file (validated)."""
    return servo_law_class(name)(robot)
