"""Exceptions for mistakes a user can make. The command line prints them as one line, `error: …`."""


class HexgaitError(Exception):
    """A user's mistake: a bad value, file or request. The message names the value and what is allowed."""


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
