"""The controllers `--controller` knows: a new controller is one module and one line here."""

from __future__ import annotations

from typing import Protocol

from hexgait.controllers.base import Controller
from hexgait.controllers.fixed import FixedGait
from hexgait.controllers.reactive import ReactiveGait
from hexgait.description import RobotDescription
from hexgait.errors import UnknownNameError
from hexgait.gait import GaitParameters


class ControllerClass(Protocol):
    """What the registry asks of a controller class: built from the robot, the gait and the pieces switched off,
    and able to say what it would refuse of a gait and pieces before it is built."""

    def __call__(self, robot: RobotDescription, gait: GaitParameters, disabled: frozenset[str]) -> Controller: ...

    def check(self, gait: GaitParameters, disabled: frozenset[str]) -> None: ...


CONTROLLERS: dict[str, ControllerClass] = {"fixed": FixedGait, "reactive": ReactiveGait}


def make_controller(
    name: str, robot: RobotDescription, gait: GaitParameters, disabled: frozenset[str] = frozenset()
) -> Controller:
    """The controller of that name for the robot and gait, with the pieces of ``disabled`` switched off; an
    unknown name raises with the available ones."""
    return _controller_class(name)(robot, gait, disabled)


def check_controller(name: str, gait: GaitParameters, disabled: frozenset[str] = frozenset()) -> None:
    """What :func:`make_controller` would refuse of that name, gait and pieces, without building the controller
    (a sweep's points are checked before any walk)."""
    _controller_class(name).check(gait, disabled)


def _controller_class(name: str) -> ControllerClass:
    """The controller class of that name; an unknown name raises with the available ones."""
    if name not in CONTROLLERS:
        raise UnknownNameError("controller", name, CONTROLLERS)
    return CONTROLLERS[name]
