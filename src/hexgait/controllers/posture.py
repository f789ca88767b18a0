"""Body posture from the footholds: the plane fitted through the stance feet, and a small motion of the body
expressed as what it does to foot targets in the body frame."""

from __future__ import annotations

import math

import numpy as np


def fit_plane(points: np.ndarray) -> np.ndarray | None:
    """The least-squares plane z = a x + b y + c through ``points`` (k, 3) m, as (a, b, c); None for fewer than
    three points or points nearly on a line (no plane)."""
    if len(points) < 3:
        return None
    design = np.column_stack([points[:, 0], points[:, 1], np.ones(len(points))])
    if np.linalg.matrix_rank(design, tol=1e-3) < 3:
        return None
    solution, *_ = np.linalg.lstsq(design, points[:, 2], rcond=None)
    return solution


def plane_height(plane: np.ndarray, x: np.ndarray | float, y: np.ndarray | float) -> np.ndarray:
    """The plane's z at (x, y), m."""
    return plane[0] * np.asarray(x) + plane[1] * np.asarray(y) + plane[2]


def plane_distance(plane: np.ndarray) -> float:
    """The distance from the origin (the body frame's) down to the plane, along its normal, m."""
    a, b, c = plane
    return float(-c / math.sqrt(1.0 + a * a + b * b))


def plane_angles(plane: np.ndarray) -> tuple[float, float]:
    """(roll, pitch) of a frame whose x–y plane is parallel to the plane z = a x + b y + c, rad (the rotation
    :func:`tilt`; pitch positive nose down)."""
    a, b, _ = plane
    pitch = -math.atan(a)
    roll = math.atan(b * math.cos(pitch))
    return roll, pitch


def plane_tilt(plane: np.ndarray) -> float:
    """The angle between the plane z = a x + b y + c and the horizontal, rad."""
    a, b, _ = plane
    return math.atan(math.hypot(a, b))


def body_moved(feet: np.ndarray, rise: float, roll: float, pitch: float) -> np.ndarray:
    """Foot targets (…, 3) in the body frame that keep the feet where they are while the body rises by ``rise`` m
    along its z axis and turns by :func:`tilt` (roll, pitch): p ↦ Rᵀ (p − rise ẑ)."""
    return (np.asarray(feet) - np.array([0.0, 0.0, rise])) @ tilt(roll, pitch)


def tilt(roll: float, pitch: float) -> np.ndarray:
    """Ry(pitch) Rx(roll), (3, 3): the yaw-free part of a rotation in z–y–x Euler angles."""
    cr, sr, cp, sp = math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch)
    rx = np.array([[1.0, 0.0, 0.0], [0.0, cr, -sr], [0.0, sr, cr]])
    ry = np.array([[cp, 0.0, sp], [0.0, 1.0, 0.0], [-sp, 0.0, cp]])
    return ry @ rx


def heading_free(rotation: np.ndarray) -> np.ndarray:
    """The rotation (3, 3) with its yaw removed (z–y–x Euler angles): the body's tilt from the horizontal."""
    yaw = math.atan2(rotation[1, 0], rotation[0, 0])
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]]) @ rotation


def roll_pitch(rotation: np.ndarray) -> tuple[float, float]:
    """(roll, pitch) of a rotation's tilt, :func:`tilt`'s angles, rad."""
    return math.atan2(rotation[2, 1], rotation[2, 2]), math.asin(max(-1.0, min(1.0, -rotation[2, 0])))
