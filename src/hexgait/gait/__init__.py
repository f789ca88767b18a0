"""The fixed gait of the paper's Sec. 3.2 and 3.4: where each foot goes, and when.

A gait is a :class:`GaitPattern` (duty factor β and each leg's lift-off phase) run by a :class:`GaitGenerator`
with :class:`GaitParameters` (cycle time, speed, yaw rate, stance). Support phases follow the recursion of Eq. 15,
transfer phases an elliptic arc; the phase durations obey Eq. 14.
"""

from hexgait.gait.generator import GaitGenerator, GaitParameters, GaitSample, GaitTrajectory
from hexgait.gait.patterns import GAIT_NAMES, GaitPattern, custom_pattern, named_pattern
from hexgait.gait.stability import stability_margin

__all__ = [
    "GAIT_NAMES",
    "GaitGenerator",
    "GaitParameters",
    "GaitPattern",
    "GaitSample",
    "GaitTrajectory",
    "custom_pattern",
    "named_pattern",
    "stability_margin",
]
