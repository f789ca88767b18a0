"""hexgait: design, simulate, measure and run the gaits of six-legged walking robots.

The package itself loads nothing heavy: ``hexgait.load_robot`` and the other names below are imported on first use,
so that the command line starts at once (and a Ctrl-C while it starts is a clean stop).
"""

from __future__ import annotations

import logging
from importlib import import_module
from importlib.metadata import PackageNotFoundError, version
from typing import TYPE_CHECKING, Any

try:
    __version__ = version("hexgait")
except PackageNotFoundError:  # running from a source tree that was never installed
    __version__ = "0+unknown"

logging.getLogger(__name__).addHandler(logging.NullHandler())  # a library's log is the application's to show

if TYPE_CHECKING:
    from hexgait.description import LEG_NAMES, RobotDescription, default_robot_path, load_robot
    from hexgait.errors import HexgaitError

_LAZY = {
    "LEG_NAMES": "hexgait.description",
    "RobotDescription": "hexgait.description",
    "default_robot_path": "hexgait.description",
    "load_robot": "hexgait.description",
    "HexgaitError": "hexgait.errors",
}

__all__ = ["LEG_NAMES", "HexgaitError", "RobotDescription", "__version__", "default_robot_path", "load_robot"]


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        return getattr(import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'hexgait' has no attribute {name!r}")
