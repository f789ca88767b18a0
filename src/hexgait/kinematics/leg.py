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
_COSINE_TOLERANCE = 1e-12  # on the knee's cosine: rounding, not a margin; anything further out is refused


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
    shape = np.shape(points)[:-1]
    points = np.asarray(points, dtype=float).reshape(-1, 3)  # one flat batch; the result takes the input's shape
    index = np.broadcast_to(geometry.indices(legs), shape).reshape(-1)
    coxa, femur, tibia, tarsus = (geometry.per_leg(geometry.lengths[:, k], index) for k in range(4))
    x, y, z = points[:, 0], points[:, 1], points[:, 2]
    # The four angles are computed in rows of one array (fewer temporaries: this runs millions of times a second).
    q = np.empty((4, len(points)))
    np.arctan2(y, x, out=q[0])  # Eq. 2
    forward = np.hypot(x, y)  # L0, Eq. 3
    forward -= coxa  # L1: femur axis to ankle, horizontally
    rise = z + tarsus  # the tarsus hangs vertically, so the ankle sits a tarsus length above the foot
    span = np.hypot(forward, rise)  # L2, Eq. 4
    span_squared = span * span
    # The knee's interior angle β (Eq. 9), by the law of cosines: its cosine outside [−1, 1] is out of reach.
    knee = femur * femur + tibia * tibia
    knee -= span_squared
    knee /= 2.0 * femur * tibia
    if not np.all(np.abs(knee) <= 1.0 + _COSINE_TOLERANCE):  # NaN fails the test too
        _refuse_reach(points, index, geometry, span)
    np.clip(knee, -1.0, 1.0, out=knee)
    np.arccos(knee, out=knee)
    # α2 (Eq. 7): the angle between the femur and the femur-to-ankle line.
    alpha2 = span_squared + femur * femur
    alpha2 -= tibia * tibia
    alpha2 /= 2.0 * span * femur
    np.clip(alpha2, -1.0, 1.0, out=alpha2)  # the clip only absorbs rounding: reach was checked
    np.arccos(alpha2, out=alpha2)
    # Angle of the femur-to-ankle line below the horizontal: π/2 − α1 of Eq. 5, valid in every quadrant.
    np.arctan2(-rise, forward, out=q[1])
    if solution == KNEE_UP:
        q[1] -= alpha2  # Eq. 8
        np.subtract(np.pi, knee, out=q[2])  # Eq. 10
    else:
        q[1] += alpha2  # Eq. 11
        np.subtract(knee, np.pi, out=q[2])  # Eq. 12
    np.subtract(np.pi / 2, q[1], out=q[3])
    q[3] -= q[2]  # Eq. 13: tarsus parallel to z
    _wrap(q)
    angles = q.T
    if check_limits:
        _check_limits(points, index, geometry, angles)
    return angles.reshape(*shape, 4)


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


def _wrap(q: np.ndarray) -> None:
    """Wrap the rows of (q1, q2, q3, q4) to (−π, π] in place: q1 comes from atan2 (only −π needs turning), q3 lies in
    [−π, π] by construction; q2 and q4 may be up to a turn outside."""
    q[0][q[0] == -np.pi] = np.pi
    q[2][q[2] == -np.pi] = np.pi
    for row in (q[1], q[3]):
        row[row > np.pi] -= 2.0 * np.pi
        row[row <= -np.pi] += 2.0 * np.pi


def _refuse_reach(points: np.ndarray, index: np.ndarray, geometry: LegGeometry, span: np.ndarray) -> None:
    """Name the first target the femur and tibia cannot reach (``span``: its ankle's distance from the femur
    axis)."""
    femur, tibia = geometry.lengths[index, 1], geometry.lengths[index, 2]
    nearest, farthest = np.abs(femur - tibia), femur + tibia
    cosine = (femur * femur + tibia * tibia - span * span) / (2.0 * femur * tibia)
    first = tuple(np.argwhere(~(np.abs(cosine) <= 1.0 + _COSINE_TOLERANCE))[0])
    raise UnreachableError(
        f"leg {geometry.names[index[first]]}: foot target {_format_point(points[first])} m (leg frame) "
        f"is out of reach: its ankle is {span[first]:.4f} m from the femur axis, and the femur and tibia "
        f"reach {nearest[first]:.4f} to {farthest[first]:.4f} m"
    )


def _check_limits(points: np.ndarray, index: np.ndarray, geometry: LegGeometry, q: np.ndarray) -> None:
    for joint in range(4):
        low = geometry.per_leg(geometry.limits[:, joint, 0], index)
        high = geometry.per_leg(geometry.limits[:, joint, 1], index)
        angle = q[..., joint]
        if np.any(angle < low) or np.any(angle > high):
            _refuse_limit(points, index, geometry, q)


def _refuse_limit(points: np.ndarray, index: np.ndarray, geometry: LegGeometry, q: np.ndarray) -> None:
    """Name the first target whose angles leave a joint's limits."""
    limits = geometry.limits[index]
    outside = (q < limits[..., 0]) | (q > limits[..., 1])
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
