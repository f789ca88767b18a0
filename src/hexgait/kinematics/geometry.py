"""The legs of a robot description as NumPy arrays, the form the vectorised kinematics works on."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hexgait.description import LEG_NAMES, RobotDescription
from hexgait.errors import HexgaitError


@dataclass(frozen=True, eq=False)
class LegGeometry:
    """Per-leg arrays derived from a :class:`~hexgait.description.RobotDescription`.

    Attributes:
        names: leg names, in :data:`~hexgait.LEG_NAMES` order.
        mount: mount positions in the body frame, shape (6, 3), m.
        yaw: mount yaw of each leg frame about the body z axis, shape (6,), rad.
        lengths: link lengths (coxa, femur, tibia, tarsus), shape (6, 4), m.
        limits: joint limits, shape (6, 4, 2), rad.
    """

    names: tuple[str, ...]
    mount: np.ndarray
    yaw: np.ndarray
    lengths: np.ndarray
    limits: np.ndarray

    @classmethod
    def from_robot(cls, robot: RobotDescription) -> LegGeometry:
        """Arrays of the robot's six legs."""
        return cls(
            names=LEG_NAMES,
            mount=np.array([[leg.mount.x, leg.mount.y, leg.mount.z] for leg in robot.legs]),
            yaw=np.array([leg.mount.yaw for leg in robot.legs]),
            lengths=np.array([leg.lengths for leg in robot.legs]),
            limits=robot.joint_limits(),
        )

    def per_leg(self, values: np.ndarray, index: np.ndarray) -> np.ndarray | float:
        """``values`` (6,), one per leg, for the legs of ``index``: the one value itself when every leg has it (no
        gathering of a million copies), else gathered, shaped as ``index``."""
        first = values[0]
        if np.all(values == first):
            return float(first)
        return values[index]

    def indices(self, legs: int | str | np.ndarray | list[int] | list[str] | None) -> np.ndarray:
        """Leg indices from leg names or indices (any shape); ``None`` means all six legs, shape (6,)."""
        if legs is None:
            return np.arange(len(self.names))
        array = np.asarray(legs)
        if array.dtype.kind in "US":
            lookup = {name: i for i, name in enumerate(self.names)}
            unknown = [name for name in array.ravel().tolist() if name not in lookup]
            if unknown:
                raise HexgaitError(f"leg {unknown[0]!r} does not exist; available legs: {', '.join(self.names)}")
            return np.vectorize(lookup.__getitem__, otypes=[np.intp])(array)
        if array.dtype.kind not in "iu" or np.any((array < 0) | (array >= len(self.names))):
            raise HexgaitError(f"leg index {array.tolist()} is not valid; valid: integers 0..{len(self.names) - 1}")
        return array.astype(np.intp)
