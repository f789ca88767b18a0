"""hexgait: design, simulate, measure and run the gaits of six-legged walking robots."""

from importlib.metadata import PackageNotFoundError, version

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
