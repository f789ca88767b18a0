"""The ground a terrain kind describes: a plane (flat, or inclined along +x), a square heightfield centred on the
world origin, where the robot starts, or boxes with vertical sides standing on the horizontal floor. Plain data and
geometry; the physics builds its MuJoCo geoms."""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from hexgait.errors import HexgaitError

DEFAULT_GRID_SPACING = 0.05  # m between heightfield points
PLANE_HALF_SIZE = 10.0  # m: a plane's extent; a robot beyond it has left the ground model
PATCH_EXTENT = 4.0  # m, side of the square patch of a generated terrain (rough, rocks, blocks, curb, stairs)
DEFAULT_EDGE_DISTANCE = 0.4  # m ahead of the start: beyond the front feet of the default stance, 0.26 m ahead
MAX_EDGE_DISTANCE = PATCH_EXTENT / 2 - 0.5  # m: the patch keeps 0.5 m of ground beyond an edge
_CHUNK = 1024  # points tested against all the boxes at once in height queries


class TerrainError(HexgaitError):
    """A terrain string or heightmap file that cannot be used."""


@dataclass(frozen=True, eq=False)
class Terrain:
    """A parsed terrain.

    Attributes:
        spec: the string it was parsed from.
        slope: inclination of a plane about the world y axis, rising along +x, rad (0 for heightfields).
        heights: heightfield altitudes, shape (rows along y, columns along x), m; ``None`` for planes.
        grid_spacing: distance between heightfield points, m.
        boxes: solid boxes with vertical sides on the horizontal floor (z = 0), each its lower and upper corner,
            shape (n, 2, 3), world frame, m; ``None`` for none. Exact: the grid spacing does not apply to them.
    """

    spec: str
    slope: float = 0.0
    heights: np.ndarray | None = field(default=None, repr=False)
    grid_spacing: float = DEFAULT_GRID_SPACING
    boxes: np.ndarray | None = field(default=None, repr=False)

    def __post_init__(self) -> None:
        if self.boxes is not None and (self.heights is not None or self.slope != 0.0):
            raise ValueError("boxes stand on the horizontal floor: a terrain with boxes has no heightfield or slope")

    @property
    def normal(self) -> np.ndarray:
        """Unit normal of the mean ground surface, world frame."""
        return np.array([-math.sin(self.slope), 0.0, math.cos(self.slope)])

    @property
    def half_extent(self) -> tuple[float, float]:
        """Half the size of the ground along x and y, m: a plane's, a heightfield's, or that of the square centred
        on the origin that the boxes reach."""
        if self.boxes is not None:
            reach = np.abs(self.boxes[:, :, :2]).max(axis=(0, 1))
            return (min(float(reach[0]), PLANE_HALF_SIZE), min(float(reach[1]), PLANE_HALF_SIZE))
        if self.heights is None:
            return (PLANE_HALF_SIZE, PLANE_HALF_SIZE)
        rows, cols = self.heights.shape
        return ((cols - 1) * self.grid_spacing / 2.0, (rows - 1) * self.grid_spacing / 2.0)

    def height_at(self, x: np.ndarray | float, y: np.ndarray | float) -> np.ndarray:
        """Ground altitude under world points (x, y), m: bilinear on a heightfield, exact on planes and boxes (the
        top of the highest box whose footprint, edges included, holds the point, else the floor)."""
        x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
        if self.boxes is not None:
            return self.highest_box_near(x, y, 0.0)
        if self.heights is None:
            return x * math.tan(self.slope) + 0.0 * y
        half_x, half_y = self.half_extent
        rows, cols = self.heights.shape
        u = np.clip((x + half_x) / self.grid_spacing, 0, cols - 1)
        v = np.clip((y + half_y) / self.grid_spacing, 0, rows - 1)
        c0, r0 = np.minimum(u.astype(int), cols - 2), np.minimum(v.astype(int), rows - 2)
        fu, fv = u - c0, v - r0
        h = self.heights
        return (
            h[r0, c0] * (1 - fu) * (1 - fv)
            + h[r0, c0 + 1] * fu * (1 - fv)
            + h[r0 + 1, c0] * (1 - fu) * fv
            + h[r0 + 1, c0 + 1] * fu * fv
        )

    def highest_box_near(self, x: np.ndarray | float, y: np.ndarray | float, reach: float) -> np.ndarray:
        """The top of the highest box whose footprint comes within ``reach`` m of each world point (x, y) along x
        and y (a square about it), else the floor, 0; m, of the points' broadcast shape."""
        if self.boxes is None:
            raise ValueError(f"terrain {self.spec!r} has no boxes")
        x, y = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
        points = np.stack([x.ravel(), y.ravel()], axis=-1)[:, None, :]  # (p, 1, 2) against the boxes' (n, 2)
        lower, upper, top = self.boxes[:, 0, :2] - reach, self.boxes[:, 1, :2] + reach, self.boxes[:, 1, 2]
        highest = np.zeros(len(points))
        for start in range(0, len(points), _CHUNK):
            chunk = points[start : start + _CHUNK]
            under = np.all((chunk >= lower) & (chunk <= upper), axis=-1)  # (chunk, n)
            highest[start : start + _CHUNK] = np.max(np.where(under, top, 0.0), axis=-1, initial=0.0)
        return highest.reshape(x.shape)


class TerrainKind(ABC):
    """One kind of terrain string, ``NAME[:ARG…]``: its syntax, what it means, and its parser."""

    name: ClassVar[str]
    syntax: ClassVar[str]  # e.g. "slope:DEG"
    meaning: ClassVar[str]

    @abstractmethod
    def parse(self, spec: str, args: list[str], grid_spacing: float) -> Terrain:
        """The terrain of ``spec`` (its arguments after the name split on ':'); a bad argument raises
        :class:`TerrainError` naming it and what is allowed."""

    def usage_error(self, spec: str) -> TerrainError:
        return TerrainError(f"terrain {spec!r}: {self.name} takes {self.syntax}")


def number(text: str, what: str, spec: str) -> float:
    """A finite number from a terrain argument."""
    try:
        value = float(text)
    except ValueError:
        raise TerrainError(f"terrain {spec!r}: {what} {text!r} is not a number") from None
    if not math.isfinite(value):
        raise TerrainError(f"terrain {spec!r}: {what} must be finite")
    return value


def length(text: str, what: str, spec: str, bounds: tuple[float, float], closed: bool = False, why: str = "") -> float:
    """A length from a terrain argument, m, within ``bounds``: (low, high], or [low, high] when ``closed``; ``why``
    says what the bounds are, after the error."""
    value = number(text, what, spec)
    low, high = bounds
    if not (low <= value if closed else low < value) or value > high:
        interval = f"{'[' if closed else '('}{low:g}, {high:g}] m"
        raise TerrainError(f"terrain {spec!r}: {what} {value} m must be in {interval}{why}")
    return value


def edge_distance(args: list[str], index: int, spec: str) -> float:
    """How far ahead of the start (along +x) an edge is, m: the argument at ``index`` if given, else the default."""
    if len(args) <= index:
        return DEFAULT_EDGE_DISTANCE
    return length(args[index], "edge distance", spec, (0.0, MAX_EDGE_DISTANCE))


def seed(text: str, spec: str) -> int:
    """A seed from a terrain argument: a whole number >= 0."""
    if not text.isdigit():
        raise TerrainError(f"terrain {spec!r}: seed {text!r} must be a whole number >= 0")
    return int(text)
