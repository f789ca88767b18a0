"""Closed-form inverse kinematics of a four-joint leg with a vertical tarsus (the paper's Eqs. 2–13).

Joint convention (binding for the whole project): the leg frame has its origin on the coxa axis, x along the leg
at q1 = 0, z up. q1 turns about z, positive counter-clockwise seen from above. q2, q3, q4 turn about parallel
horizontal axes, each positive when it pitches its distal link *downward* relative to the previous link; all
zero is the leg straight and horizontal. The foot is then at

    r = Lc + Lf cos q2 + Lt cos(q2 + q3) + La cos(q2 + q3 + q4)
    z = −(Lf sin q2 + Lt sin(q2 + q3) + La sin(q2 + q3 + q4))
    (x, y) = r (cos q1, sin q1)

and the tarsus is vertical when q2 + q3 + q4 = π/2 (Eq. 13).

The paper's Eq. 5, α1 = arctan(L1 / Z), breaks when the ankle is level with or above the femur axis (low body
heights); here the direction of the femur-to-ankle line is taken with ``atan2``, which is valid everywhere.
"""

from __future__ import annotations

from typing import Literal

import numpy as np

from hexgait.errors import JointLimitError, UnreachableError
from hexgait.kinematics.geometry import LegGeometry

KNEE_UP: Literal[1] = 1
"""Solution 1 of the paper (Eqs. 8, 10): the femur raised, the knee above the femur–ankle line."""

KNEE_DOWN: Literal[2] = 2
"""Solution 2 of the paper (Eqs. 11, 12): the mirror configuration, knee below the femur–ankle line."""

JOINT_SYMBOLS = ("coxa q1", "femur q2", "tibia q3", "tarsus q4")
_REACH_TOLERANCE = 1e-12  # m: rounding, not a margin; anything further out is refused


def inverse_kinematics(
    points: np.ndarray,
    geometry: LegGeometry,
    legs: np.ndarray | int | str | None = None,
    solution: int = KNEE_UP,
    check_limits: bool = True,
) -> np.ndarray:
    """Joint angles (q1, q2, q3, q4) that put each foot on its target with the tarsus vertical.

    Args:
        points: foot targets in each leg's own frame, shape (..., 3), m.
        geometry: the legs' arrays.
        legs: leg indices or names, broadcast against ``points.shape[:-1]``; ``None`` means the six legs
            along the second-to-last axis of ``points``.
        solution: :data:`KNEE_UP` (1, the paper's choice) or :data:`KNEE_DOWN` (2).
        check_limits: refuse solutions outside the joint limits (on by default).

    Returns:
        Joint angles, shape (..., 4), rad, each wrapped to (−π, π].

    Raises:
        UnreachableError: a target the femur and tibia cannot reach, naming the leg, target and reach.
        JointLimitError: a solution outside a joint's limits, naming the leg, joint, angle and limits.
    """
    if solution not in (KNEE_UP, KNEE_DOWN):
        raise ValueError(f"solution must be {KNEE_UP} or {KNEE_DOWN}, got {solution!r}")
    points = np.asarray(points, dtype=float)
    index = np.broadcast_to(geometry.indices(legs), points.shape[:-1])
    lengths = geometry.lengths[index]
    coxa, femur, tibia, tarsus = (lengths[..., k] for k in range(4))
    x, y, z = points[..., 0], points[..., 1], points[..., 2]

    q1 = np.arctan2(y, x)  # Eq. 2
    horizontal = np.hypot(x, y)  # L0, Eq. 3
    # The tarsus hangs vertically, so the ankle sits a tarsus length above the foot.
    forward = horizontal - coxa  # L1: femur axis to ankle, horizontally
    rise = z + tarsus  # femur axis to ankle, vertically
    span = np.hypot(forward, rise)  # L2, Eq. 4
    _check_reach(points, index, geometry, span, femur, tibia)

    # Angle of the femur-to-ankle line below the horizontal: π/2 − α1 of Eq. 5, valid in every quadrant.
    depression = np.arctan2(-rise, forward)
    alpha2 = _law_of_cosines(tibia, span, femur)  # Eq. 7: angle between femur and the femur-to-ankle line
    knee = _law_of_cosines(span, femur, tibia)  # Eq. 9: the knee's interior angle β
    if solution == KNEE_UP:
        q2 = depression - alpha2  # Eq. 8
        q3 = np.pi - knee  # Eq. 10
    else:
        q2 = depression + alpha2  # Eq. 11
        q3 = -(np.pi - knee)  # Eq. 12
    q4 = np.pi / 2 - q2 - q3  # Eq. 13: tarsus parallel to z
    q = _wrap(np.stack([q1, q2, q3, q4], axis=-1))
    if check_limits:
        _check_limits(points, index, geometry, q)
    return q


def forward_kinematics(q: np.ndarray, geometry: LegGeometry, legs: np.ndarray | int | str | None = None) -> np.ndarray:
    """Foot positions in each leg's frame for joint angles ``q`` of shape (..., 4), rad → (..., 3), m."""
    return joint_positions(q, geometry, legs)[..., -1, :]


def joint_positions(q: np.ndarray, geometry: LegGeometry, legs: np.ndarray | int | str | None = None) -> np.ndarray:
    """Positions of the coxa, femur, tibia and tarsus axes and of the foot, in each leg's frame.

    ``q`` has shape (..., 4), rad; the result has shape (..., 5, 3), m, from the mount to the foot.
    """
    q = np.asarray(q, dtype=float)
    index = np.broadcast_to(geometry.indices(legs), q.shape[:-1])
    lengths = geometry.lengths[index]
    pitch = np.cumsum(q[..., 1:], axis=-1)  # absolute downward pitch of femur, tibia, tarsus
    # In the leg's vertical plane: horizontal distance r from the coxa axis, height z.
    r_steps = np.concatenate([lengths[..., :1], lengths[..., 1:] * np.cos(pitch)], axis=-1)
    z_steps = np.concatenate([np.zeros_like(lengths[..., :1]), -lengths[..., 1:] * np.sin(pitch)], axis=-1)
    r = np.concatenate([np.zeros_like(r_steps[..., :1]), np.cumsum(r_steps, axis=-1)], axis=-1)
    z = np.concatenate([np.zeros_like(z_steps[..., :1]), np.cumsum(z_steps, axis=-1)], axis=-1)
    c, s = np.cos(q[..., :1]), np.sin(q[..., :1])
    return np.stack([r * c, r * s, z], axis=-1)


def _law_of_cosines(opposite: np.ndarray, side_a: np.ndarray, side_b: np.ndarray) -> np.ndarray:
    """The angle between sides a and b of a triangle, facing ``opposite``."""
    cosine = (side_a**2 + side_b**2 - opposite**2) / (2.0 * side_a * side_b)
    return np.arccos(np.clip(cosine, -1.0, 1.0))  # the clip only absorbs rounding: reach was checked


def _wrap(angle: np.ndarray) -> np.ndarray:
    wrapped = np.mod(angle + np.pi, 2.0 * np.pi) - np.pi
    return np.where(wrapped == -np.pi, np.pi, wrapped)


def _check_reach(
    points: np.ndarray,
    index: np.ndarray,
    geometry: LegGeometry,
    span: np.ndarray,
    femur: np.ndarray,
    tibia: np.ndarray,
) -> None:
    nearest = np.maximum(np.abs(femur - tibia), _REACH_TOLERANCE)
    farthest = femur + tibia
    bad = (span < nearest - _REACH_TOLERANCE) | (span > farthest + _REACH_TOLERANCE) | ~np.isfinite(span)
    if not np.any(bad):
        return
    first = tuple(np.argwhere(bad)[0])
    raise UnreachableError(
        f"leg {geometry.names[index[first]]}: foot target {_format_point(points[first])} m (leg frame) "
        f"is out of reach: its ankle is {span[first]:.4f} m from the femur axis, and the femur and tibia "
        f"reach {nearest[first]:.4f} to {farthest[first]:.4f} m"
    )


def _check_limits(points: np.ndarray, index: np.ndarray, geometry: LegGeometry, q: np.ndarray) -> None:
    limits = geometry.limits[index]
    outside = (q < limits[..., 0]) | (q > limits[..., 1])
    if not np.any(outside):
        return
    *where, joint = tuple(np.argwhere(outside)[0])
    first = tuple(where)
    low, high = limits[first][joint]
    angle = q[first][joint]
    raise JointLimitError(
        f"leg {geometry.names[index[first]]}: foot target {_format_point(points[first])} m (leg frame) needs "
        f"{JOINT_SYMBOLS[joint]} = {angle:.4f} rad ({np.degrees(angle):.1f}°), outside its limits "
        f"[{low:.4f}, {high:.4f}] rad ([{np.degrees(low):.1f}°, {np.degrees(high):.1f}°])"
    )


def _format_point(point: np.ndarray) -> str:
    return "(" + ", ".join(f"{v:.4f}" for v in point) + ")"
