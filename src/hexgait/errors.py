"""Exceptions for mistakes a user can make and for faults of the machine. The command line prints either as one
line, `error: …`: a mistake exits with status 2, a fault with status 1."""

from __future__ import annotations

from collections.abc import Iterable


class HexgaitError(Exception):
    """A user's mistake: a bad value, file or request. The message names the value and what is allowed."""


class UnknownNameError(HexgaitError):
    """A name that is not one of the known ones: a gait, a leg, a terrain kind, a servo law, a study, …"""

    def __init__(self, kind: str, value: object, choices: Iterable[str]) -> None:
        self.kind, self.value, self.choices = kind, value, tuple(choices)
        super().__init__(f"{kind} {value!r} does not exist; available: {', '.join(self.choices)}")


class RobotDescriptionError(HexgaitError):
    """A robot description file that cannot be read or does not validate."""


class UnreachableError(HexgaitError):
    """A foot target outside a leg's workspace."""


class JointLimitError(HexgaitError):
    """A foot target whose inverse kinematics needs a joint angle outside the joint's limits."""


class GaitError(HexgaitError):
    """Gait parameters that do not describe a valid gait."""


class FaultError(Exception):
    """A fault of the machine, not a mistake of the user (a bus that stopped answering, a servo alarm): the command
    line prints `error: …` and exits with status 1."""
