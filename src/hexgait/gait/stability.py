"""Static stability: how far the centre of mass's ground projection is inside the support polygon."""

from __future__ import annotations

import numpy as np


def stability_margin(center_of_mass: np.ndarray, feet: np.ndarray) -> float:
    """Signed distance from the centre of mass to the edge of the support polygon, m.

    Args:
        center_of_mass: shape (2,) or (3,); only x, y are used (projection along the body z axis).
        feet: the feet in contact, shape (k, 2) or (k, 3).

    Returns:
        The distance to the nearest edge of the convex hull of the feet, positive when the projection is inside
        the polygon, negative (minus the distance to the hull) when outside or when fewer than three feet make
        no polygon; ``-inf`` with no foot on the ground.
    """
    point = np.asarray(center_of_mass, dtype=float)[:2]
    feet = np.asarray(feet, dtype=float)
    if len(feet) == 0:
        return -np.inf
    feet = feet[:, :2]
    hull = _convex_hull(feet)
    edges = np.roll(hull, -1, axis=0) - hull
    distance = min(_segment_distance(point, a, d) for a, d in zip(hull, edges, strict=True))
    if len(hull) < 3:
        return -distance
    cross = edges[:, 0] * (point[1] - hull[:, 1]) - edges[:, 1] * (point[0] - hull[:, 0])
    return distance if np.all(cross >= 0.0) else -distance


def _convex_hull(points: np.ndarray) -> np.ndarray:
    """Counter-clockwise convex hull (Andrew's monotone chain), collinear points dropped."""
    unique = np.unique(points, axis=0)
    if len(unique) < 3:
        return unique

    def half(ordered: np.ndarray) -> list[np.ndarray]:
        chain: list[np.ndarray] = []
        for p in ordered:
            while len(chain) >= 2 and _turn(chain[-2], chain[-1], p) <= 0.0:
                chain.pop()
            chain.append(p)
        return chain

    lower, upper = half(unique), half(unique[::-1])
    return np.array(lower[:-1] + upper[:-1])


def _turn(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> float:
    return float((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]))


def _segment_distance(point: np.ndarray, start: np.ndarray, direction: np.ndarray) -> float:
    length2 = float(direction @ direction)
    along = 0.0 if length2 == 0.0 else float(np.clip((point - start) @ direction / length2, 0.0, 1.0))
    return float(np.linalg.norm(point - start - along * direction))
