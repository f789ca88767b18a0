"""Static stability: how far the centre of mass's ground projection is inside the support polygon.

A support polygon has at most six corners, so this works on Python floats: NumPy's per-call overhead on arrays
that small would cost more than the arithmetic (the margin is taken at every control tick of every walk).
"""

from __future__ import annotations

import math

import numpy as np

Point = tuple[float, float]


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
    px, py = (float(v) for v in np.asarray(center_of_mass, dtype=float)[:2])
    feet = np.asarray(feet, dtype=float)
    if len(feet) == 0:
        return -math.inf
    hull = _convex_hull(sorted({(float(x), float(y)) for x, y in feet[:, :2]}))
    edges = [(bx - ax, by - ay) for (ax, ay), (bx, by) in zip(hull, hull[1:] + hull[:1], strict=True)]
    distance = min(_segment_distance(px, py, a, d) for a, d in zip(hull, edges, strict=True))
    if len(hull) < 3:
        return -distance
    inside = all(dx * (py - ay) - dy * (px - ax) >= 0.0 for (ax, ay), (dx, dy) in zip(hull, edges, strict=True))
    return distance if inside else -distance


def _convex_hull(points: list[Point]) -> list[Point]:
    """Counter-clockwise convex hull (Andrew's monotone chain) of points sorted and distinct, collinear points
    dropped."""
    if len(points) < 3:
        return points

    def half(ordered: list[Point]) -> list[Point]:
        chain: list[Point] = []
        for p in ordered:
            while len(chain) >= 2 and _turn(chain[-2], chain[-1], p) <= 0.0:
                chain.pop()
            chain.append(p)
        return chain

    lower, upper = half(points), half(points[::-1])
    return lower[:-1] + upper[:-1]


def _turn(a: Point, b: Point, c: Point) -> float:
    return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])


def _segment_distance(px: float, py: float, start: Point, direction: Point) -> float:
    (sx, sy), (dx, dy) = start, direction
    length2 = dx * dx + dy * dy
    along = 0.0 if length2 == 0.0 else min(1.0, max(0.0, ((px - sx) * dx + (py - sy) * dy) / length2))
    return math.sqrt((px - sx - along * dx) ** 2 + (py - sy - along * dy) ** 2)
