"""The ground under a walk as a triangle mesh and grid lines, from the terrain's own heights
(:meth:`~hexgait.terrain.Terrain.height_at`): a plane's slope, or a heightfield sampled at its grid points."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hexgait.terrain import Terrain

MARGIN = 0.5  # m of ground shown around the walked path
PLANE_SPACING = 0.1  # m between the vertices (and grid lines) of a plane's mesh
_LIFT = 5e-4  # m: grid lines float this far above the surface so that it does not hide them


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
    vertices = np.stack([gx, gy, terrain.height_at(gx, gy)], axis=-1).reshape(-1, 3)
    cols = len(xs)
    corner = (np.arange(len(ys) - 1)[:, None] * cols + np.arange(cols - 1)[None, :]).ravel()
    faces = np.concatenate(
        [
            np.stack([corner, corner + 1, corner + cols + 1], -1),
            np.stack([corner, corner + cols + 1, corner + cols], -1),
        ]
    )
    return GroundMesh(vertices, faces.astype(np.uint32), _grid_lines(terrain, xs, ys))


def _axis(low: float, high: float, origin: float, spacing: float) -> np.ndarray:
    """Grid coordinates ``origin + k spacing`` covering [low, high], at least two."""
    first, last = np.floor((low - origin) / spacing), np.ceil((high - origin) / spacing)
    return origin + spacing * np.arange(first, max(last, first + 1) + 1)


def _grid_lines(terrain: Terrain, xs: np.ndarray, ys: np.ndarray) -> np.ndarray:
    """Lines along x and y through the mesh's vertices, a segment per cell edge, on the surface."""
    gx, gy = np.meshgrid(xs, ys)
    surface = np.stack([gx, gy, terrain.height_at(gx, gy) + _LIFT], axis=-1)
    along_x = np.stack([surface[:, :-1], surface[:, 1:]], axis=-2).reshape(-1, 2, 3)
    along_y = np.stack([surface[:-1, :], surface[1:, :]], axis=-2).reshape(-1, 2, 3)
    return np.concatenate([along_x, along_y])
