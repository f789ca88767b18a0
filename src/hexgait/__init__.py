"""hexgait: design, simulate, measure and run the gaits of six-legged walking robots."""

import os
import sys
from importlib.metadata import PackageNotFoundError, version

# MuJoCo chooses its GL backend when it is first imported; without a display, GLFW cannot open a context, so
# off-screen rendering (videos) goes through EGL unless the user chose otherwise.
if sys.platform.startswith("linux") and not os.environ.get("DISPLAY"):
    os.environ.setdefault("MUJOCO_GL", "egl")

from hexgait.description import LEG_NAMES, RobotDescription, default_robot_path, load_robot
from hexgait.errors import HexgaitError

try:
    __version__ = version("hexgait")
except PackageNotFoundError:  # running from a source tree that was never installed
    __version__ = "0+unknown"

__all__ = [
    "LEG_NAMES",
    "HexgaitError",
    "RobotDescription",
    "__version__",
    "default_robot_path",
    "load_robot",
]
