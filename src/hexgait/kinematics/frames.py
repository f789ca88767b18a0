"""Homogeneous transforms between the body frame and the leg frames (the paper's Eq. 1).

Leg frame i has its origin at the leg's mount on the coxa axis and is yawed by the mount's yaw about the body
z axis, so that (r_P/0 in body, 1) = T_0,i (r_P/i in leg i, 1).
"""

from __future__ import annotations

import numpy as np

from hexgait.kinematics.geometry import LegGeometry


def leg_transforms(geometry: LegGeometry, legs: np.ndarray | None = None) -> np.ndarray:
    """T_0,i of Eq. 1 for the given legs, shape (..., 4, 4): leg-frame coordinates to body-frame ones."""
    index = geometry.indices(legs)
    yaw = geometry.yaw[index]
    c, s = np.cos(yaw), np.sin(yaw)
    transform = np.zeros((*index.shape, 4, 4))
    transform[..., 0, 0], transform[..., 0, 1] = c, -s
    transform[..., 1, 0], transform[..., 1, 1] = s, c
    transform[..., 2, 2] = 1.0
    transform[..., :3, 3] = geometry.mount[index]
    transform[..., 3, 3] = 1.0
    return transform


def leg_to_body(points: np.ndarray, geometry: LegGeometry, legs: np.ndarray | None = None) -> np.ndarray:
    """Points given in their leg's frame, expressed in the body frame (Eq. 1). Shapes (..., 3) → (..., 3), m."""
    points = np.asarray(points, dtype=float)
    index = np.broadcast_to(geometry.indices(legs), points.shape[:-1])
    rotation, offset = _rotation_and_offset(geometry, index)
    return np.einsum("...ij,...j->...i", rotation, points) + offset


def body_to_leg(points: np.ndarray, geometry: LegGeometry, legs: np.ndarray | None = None) -> np.ndarray:
    """Points given in the body frame, expressed in their leg's frame (Eq. 1 inverted). Shapes (..., 3), m."""
    points = np.asarray(points, dtype=float)
    index = np.broadcast_to(geometry.indices(legs), points.shape[:-1])
    rotation, offset = _rotation_and_offset(geometry, index)
    return np.einsum("...ji,...j->...i", rotation, points - offset)


def leg_vectors_to_body(vectors: np.ndarray, geometry: LegGeometry) -> np.ndarray:
    """Vectors (a force, a velocity) given in each leg's frame, (..., 6, 3), turned into the body frame (Eq. 1's
    rotation, without its translation)."""
    vectors = np.asarray(vectors, dtype=float)
    c, s = np.cos(geometry.yaw), np.sin(geometry.yaw)
    x, y = vectors[..., 0], vectors[..., 1]
    return np.stack([c * x - s * y, s * x + c * y, vectors[..., 2]], axis=-1)


def body_vectors_to_leg(vectors: np.ndarray, geometry: LegGeometry) -> np.ndarray:
    """Vectors given in the body frame, one for each leg, (..., 6, 3), turned into each leg's frame: the inverse of
    :func:`leg_vectors_to_body`."""
    vectors = np.asarray(vectors, dtype=float)
    c, s = np.cos(geometry.yaw), np.sin(geometry.yaw)
    x, y = vectors[..., 0], vectors[..., 1]
    return np.stack([c * x + s * y, -s * x + c * y, vectors[..., 2]], axis=-1)


def _rotation_and_offset(geometry: LegGeometry, index: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    # The rotation and translation blocks of T_0,i; applying them directly avoids 4-vectors in the batch.
    yaw = geometry.yaw[index]
    c, s, zero, one = np.cos(yaw), np.sin(yaw), np.zeros_like(yaw), np.ones_like(yaw)
    rotation = np.stack([np.stack([c, -s, zero], -1), np.stack([s, c, zero], -1), np.stack([zero, zero, one], -1)], -2)
    return rotation, geometry.mount[index]
