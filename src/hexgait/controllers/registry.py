"""The controllers `--controller` knows: a new controller is one module and one line here."""

from __future__ import annotations

from collections.abc import Callable

from hexgait.controllers.base import Controller
from hexgait.controllers.fixed import FixedGait
from hexgait.description import RobotDescription
from hexgait.errors import UnknownNameError
from hexgait.gait import GaitParameters

ControllerFactory = Callable[[RobotDescription, GaitParameters], Controller]

CONTROLLERS: dict[str, ControllerFactory] = {"fixed": FixedGait}


def make_controller(name: str, robot: RobotDescription, gait: GaitParameters) -> Controller:
    """The controller of that name for the robot and gait; an unknown name raises with the available ones."""
    if name not in CONTROLLERS:
        raise UnknownNameError("controller", name, CONTROLLERS)
    return CONTROLLERS[name](robot, gait)
