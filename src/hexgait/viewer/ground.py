"""The ground under a walk as a triangle mesh and grid lines, from the terrain's own heights
(:meth:`~hexgait.terrain.Terrain.height_at`): a plane's slope, or a heightfield sampled at its grid points; a
terrain's boxes are drawn as they are, their tops and vertical sides, on the floor's plane."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hexgait.terrain import Terrain

MARGIN = 0.5  # m of ground shown around the walked path
PLANE_SPACING = 0.1  # m between the vertices (and grid lines) of a plane's mesh
_LIFT = 5e-4  # m: grid lines float this far above the surface so that it does not hide them
# A box's 8 corners: its bottom, then its top, each counter-clockwise from (x_min, y_min) seen from above.
_BOX_QUADS = np.array([[4, 5, 6, 7], [0, 1, 5, 4], [1, 2, 6, 5], [2, 3, 7, 6], [3, 0, 4, 7]])  # top, then sides
_BOX_EDGES = np.array([[4, 5], [5, 6], [6, 7], [7, 4], [0, 4], [1, 5], [2, 6], [3, 7]])  # the top's, the sides'


@dataclass(frozen=True, eq=False)
class GroundMesh:
    """Vertices (v, 3) m and triangles (f, 3) of the ground, and its grid lines as segments (s, 2, 3) m."""

    vertices: np.ndarray
    faces: np.ndarray
    lines: np.ndarray


def ground_mesh(terrain: Terrain, path: np.ndarray, margin: float = MARGIN) -> GroundMesh:
    """The ground within ``margin`` m of the points ``path`` (..., 3) m (the body's and feet's), world frame."""
    points = np.asarray(path, dtype=float).reshape(-1, 3)
    low, high = points[:, :2].min(axis=0) - margin, points[:, :2].max(axis=0) + margin
    if terrain.heights is None:
        xs, ys = _axis(low[0], high[0], 0.0, PLANE_SPACING), _axis(low[1], high[1], 0.0, PLANE_SPACING)
    else:  # on the heightfield's own grid, whose points are exact
        half_x, half_y = terrain.half_extent
        spacing = terrain.grid_spacing
        xs = _axis(max(low[0], -half_x), min(high[0], half_x), -half_x, spacing)
        ys = _axis(max(low[1], -half_y), min(high[1], half_y), -half_y, spacing)
    gx, gy = np.meshgrid(xs, ys)  # (rows along y, columns along x)
    vertices = np.stack([gx, gy, _surface(terrain, gx, gy)], axis=-1).reshape(-1, 3)
    cols = len(xs)
    corner = (np.arange(len(ys) - 1)[:, None] * cols + np.arange(cols - 1)[None, :]).ravel()
    faces = np.concatenate(
        [
            np.stack([corner, corner + 1, corner + cols + 1], -1),
            np.stack([corner, corner + cols + 1, corner + cols], -1),
        ]
    )
    lines = _grid_lines(terrain, xs, ys)
    if terrain.boxes is not None:
        corners = _box_corners(terrain.boxes, np.array([xs[0], ys[0]]), np.array([xs[-1], ys[-1]]))
        quads = len(vertices) + 8 * np.arange(len(corners))[:, None, None] + _BOX_QUADS  # (boxes, 5, 4)
        boxes = np.concatenate([quads[..., [0, 1, 2]], quads[..., [0, 2, 3]]], axis=1).reshape(-1, 3)
        vertices, faces = np.concatenate([vertices, corners.reshape(-1, 3)]), np.concatenate([faces, boxes])
        edges = corners[:, _BOX_EDGES].reshape(-1, 2, 3)
        edges[..., 2] += _LIFT
        lines = np.concatenate([lines, edges])
    return GroundMesh(vertices, faces.astype(np.uint32), lines)


def _surface(terrain: Terrain, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """The altitude of the mesh's grid: the terrain's, or the floor's (0) under boxes, which are drawn apart."""
    return np.zeros_like(x) if terrain.boxes is not None else terrain.height_at(x, y)


def _box_corners(boxes: np.ndarray, low: np.ndarray, high: np.ndarray) -> np.ndarray:
    """The 8 corners (k, 8, 3) of the boxes (n, 2, 3) over the window [low, high] (x, y), each cut to it, from the
    floor to its top (the part below the floor is out of sight)."""
    lower, upper = np.maximum(boxes[:, 0, :2], low), np.minimum(boxes[:, 1, :2], high)
    shown = np.all(lower < upper, axis=-1)
    lower, upper, top = lower[shown], upper[shown], boxes[shown, 1, 2]
    x = np.stack([lower[:, 0], upper[:, 0], upper[:, 0], lower[:, 0]], axis=-1)  # (k, 4)
    y = np.stack([lower[:, 1], lower[:, 1], upper[:, 1], upper[:, 1]], axis=-1)
    z = np.concatenate([np.zeros_like(x), np.repeat(top[:, None], 4, axis=1)], axis=1)
    return np.stack([np.tile(x, 2), np.tile(y, 2), z], axis=-1)


def _axis(low: float, high: float, origin: float, spacing: float) -> np.ndarray:
    """Grid coordinates ``origin + k spacing`` covering [low, high], at least two."""
    first, last = np.floor((low - origin) / spacing), np.ceil((high - origin) / spacing)
    return origin + spacing * np.arange(first, max(last, first + 1) + 1)


def _grid_lines(terrain: Terrain, xs: np.ndarray, ys: np.ndarray) -> np.ndarray:
    """Lines along x and y through the mesh's vertices, a segment per cell edge, on the surface."""
    gx, gy = np.meshgrid(xs, ys)
    surface = np.stack([gx, gy, _surface(terrain, gx, gy) + _LIFT], axis=-1)
    along_x = np.stack([surface[:, :-1], surface[:, 1:]], axis=-2).reshape(-1, 2, 3)
    along_y = np.stack([surface[:-1, :], surface[1:, :]], axis=-2).reshape(-1, 2, 3)
    return np.concatenate([along_x, along_y])
