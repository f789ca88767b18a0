"""Orientations: a unit quaternion (w, x, y, z), as MuJoCo and an IMU report it, as a rotation matrix."""

from __future__ import annotations

import numpy as np


def quaternion_matrix(quat: np.ndarray) -> np.ndarray:
    """The rotation (3, 3) of a quaternion (w, x, y, z), normalised first: body-frame vectors to world-frame ones."""
    w, x, y, z = np.asarray(quat, dtype=float) / np.linalg.norm(quat)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )
