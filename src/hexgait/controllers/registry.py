"""The controllers `--controller` knows: a new controller is one module and one line here."""

from __future__ import annotations

from collections.abc import Callable

from hexgait.controllers.base import Controller
from hexgait.controllers.fixed import FixedGait
from hexgait.controllers.reactive import ReactiveGait
from hexgait.description import RobotDescription
from hexgait.errors import UnknownNameError
from hexgait.gait import GaitParameters

ControllerFactory = Callable[[RobotDescription, GaitParameters, frozenset[str]], Controller]
"""(robot, gait, the pieces switched off) → a controller."""

CONTROLLERS: dict[str, ControllerFactory] = {"fixed": FixedGait, "reactive": ReactiveGait}


def make_controller(
    name: str, robot: RobotDescription, gait: GaitParameters, disabled: frozenset[str] = frozenset()
) -> Controller:
    """The controller of that name for the robot and gait, with the pieces of ``disabled`` switched off; an
    unknown name raises with the available ones."""
    if name not in CONTROLLERS:
        raise UnknownNameError("controller", name, CONTROLLERS)
    return CONTROLLERS[name](robot, gait, disabled)
