"""The ground the robot walks on: flat, an inclined plane, a random rough heightfield, or a user heightmap.

A terrain is written as a short string (the ``--terrain`` option):

==============================  ==========================================================================
``flat``                        a horizontal plane
``slope:DEG``                   a plane inclined by DEG degrees, rising along +x
``rough:MAX_M[:SEED]``          a heightfield whose grid altitudes are uniform in [0, MAX_M] (the paper's
                                Fig. 11), seeded (default seed 0)
``heightmap:FILE[:MAX_M]``      a heightfield from a CSV file of altitudes in metres, or a grayscale PNG
                                scaled so that white is MAX_M (required for PNG)
==============================  ==========================================================================

Heightfields are square grids with ``grid_spacing`` metres between points, centred on the world origin, where
the robot starts.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import mujoco
import numpy as np

from hexgait.errors import HexgaitError

TERRAIN_KINDS = ("flat", "slope", "rough", "heightmap")
DEFAULT_GRID_SPACING = 0.05  # m between heightfield points
DEFAULT_ROUGH_EXTENT = 4.0  # m, side of the square rough patch
_PLANE_HALF_SIZE = 10.0  # m
_HFIELD_BASE = 0.05  # m of solid below the lowest heightfield point


class TerrainError(HexgaitError):
    """A terrain string or heightmap file that cannot be used."""


@dataclass(frozen=True, eq=False)
class Terrain:
    """A parsed terrain.

    Attributes:
        spec: the string it was parsed from.
        kind: one of :data:`TERRAIN_KINDS`.
        slope: inclination of a plane, rad (0 unless ``slope``).
        heights: heightfield altitudes, shape (rows along y, columns along x), m; ``None`` for planes.
        grid_spacing: distance between heightfield points, m.
    """

    spec: str
    kind: str
    slope: float = 0.0
    heights: np.ndarray | None = field(default=None, repr=False)
    grid_spacing: float = DEFAULT_GRID_SPACING

    @property
    def normal(self) -> np.ndarray:
        """Unit normal of the mean ground surface, world frame."""
        return np.array([-math.sin(self.slope), 0.0, math.cos(self.slope)])

    @property
    def half_extent(self) -> tuple[float, float]:
        """Half the size of a heightfield along x and y, m."""
        if self.heights is None:
            return (_PLANE_HALF_SIZE, _PLANE_HALF_SIZE)
        rows, cols = self.heights.shape
        return ((cols - 1) * self.grid_spacing / 2.0, (rows - 1) * self.grid_spacing / 2.0)

    def height_at(self, x: np.ndarray | float, y: np.ndarray | float) -> np.ndarray:
        """Ground altitude under world points (x, y), m: bilinear on a heightfield, exact on planes."""
        x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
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

    def add_to(self, spec: mujoco.MjSpec, friction: float) -> mujoco.MjsGeom:
        """Add the ground geom (and its heightfield asset) to a model spec; returns the geom."""
        if self.heights is None:
            geom = spec.worldbody.add_geom(
                name="ground",
                type=mujoco.mjtGeom.mjGEOM_PLANE,
                size=[_PLANE_HALF_SIZE, _PLANE_HALF_SIZE, 0.1],
                quat=_pitch_quat(-self.slope),
            )
        else:
            low, high = float(self.heights.min()), float(self.heights.max())
            half_x, half_y = self.half_extent
            spec.add_hfield(
                name="terrain",
                size=[half_x, half_y, max(high - low, 1e-6), _HFIELD_BASE],
                nrow=self.heights.shape[0],
                ncol=self.heights.shape[1],
                userdata=self.heights.ravel().tolist(),
            )
            geom = spec.worldbody.add_geom(
                name="ground", type=mujoco.mjtGeom.mjGEOM_HFIELD, hfieldname="terrain", pos=[0.0, 0.0, low]
            )
        geom.friction = [friction, 0.005, 0.0001]
        return geom


def parse_terrain(text: str, grid_spacing: float = DEFAULT_GRID_SPACING) -> Terrain:
    """A :class:`Terrain` from its string form (see the module docstring)."""
    if not (math.isfinite(grid_spacing) and 0.005 <= grid_spacing <= 1.0):
        raise TerrainError(f"grid spacing {grid_spacing} m: must be between 0.005 and 1 m")
    kind, _, rest = text.strip().partition(":")
    args = rest.split(":") if rest else []
    if kind == "flat" and not args:
        return Terrain(spec=text, kind="flat")
    if kind == "slope" and len(args) == 1:
        degrees = _number(args[0], "slope angle", text)
        if not 0.0 <= degrees < 90.0:
            raise TerrainError(f"terrain {text!r}: slope angle {degrees}° must be in [0, 90)")
        return Terrain(spec=text, kind="slope", slope=math.radians(degrees))
    if kind == "rough" and len(args) in (1, 2):
        return _rough(text, args, grid_spacing)
    if kind == "heightmap" and len(args) in (1, 2):
        return _heightmap(text, args, grid_spacing)
    raise TerrainError(
        f"terrain {text!r} is not valid; use flat, slope:DEG, rough:MAX_HEIGHT_M[:SEED] or "
        "heightmap:FILE.csv|FILE.png[:MAX_HEIGHT_M]"
    )


def _rough(text: str, args: list[str], grid_spacing: float) -> Terrain:
    max_height = _number(args[0], "maximum altitude", text)
    if not 0.0 < max_height <= 1.0:
        raise TerrainError(f"terrain {text!r}: maximum altitude {max_height} m must be in (0, 1]")
    seed = 0
    if len(args) == 2:
        if not args[1].isdigit():
            raise TerrainError(f"terrain {text!r}: seed {args[1]!r} must be a whole number >= 0")
        seed = int(args[1])
    points = round(DEFAULT_ROUGH_EXTENT / grid_spacing) + 1
    heights = np.random.default_rng(seed).uniform(0.0, max_height, size=(points, points))
    return Terrain(spec=text, kind="rough", heights=heights, grid_spacing=grid_spacing)


def _heightmap(text: str, args: list[str], grid_spacing: float) -> Terrain:
    path = Path(args[0])
    if not path.is_file():
        raise TerrainError(f"terrain {text!r}: heightmap file {str(path)!r} does not exist")
    suffix = path.suffix.lower()
    if suffix == ".png":
        if len(args) != 2:
            raise TerrainError(f"terrain {text!r}: a PNG heightmap needs its white altitude, heightmap:FILE.png:MAX_M")
        max_height = _number(args[1], "maximum altitude", text)
        heights = _png_gray(path) * max_height
    elif suffix == ".csv":
        if len(args) != 1:
            raise TerrainError(f"terrain {text!r}: a CSV heightmap is in metres already; drop the :MAX_M")
        try:
            heights = np.loadtxt(path, delimiter=",", ndmin=2)
        except ValueError as exc:
            raise TerrainError(f"terrain {text!r}: {path} is not a CSV of numbers: {exc}") from None
    else:
        raise TerrainError(f"terrain {text!r}: heightmap must be a .csv or .png file, not {suffix or 'no suffix'!r}")
    if heights.shape[0] < 2 or heights.shape[1] < 2 or not np.all(np.isfinite(heights)):
        raise TerrainError(f"terrain {text!r}: need a grid of at least 2 × 2 finite altitudes, got {heights.shape}")
    return Terrain(spec=text, kind="heightmap", heights=heights[::-1].copy(), grid_spacing=grid_spacing)


def _png_gray(path: Path) -> np.ndarray:
    from matplotlib import image  # only for PNG heightmaps

    pixels = image.imread(path)
    if pixels.ndim == 3:
        pixels = pixels[..., :3].mean(axis=-1)
    return np.asarray(pixels, dtype=float)


def _number(text: str, what: str, spec: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise TerrainError(f"terrain {spec!r}: {what} {text!r} is not a number") from None
    if not math.isfinite(value):
        raise TerrainError(f"terrain {spec!r}: {what} must be finite")
    return value


def _pitch_quat(angle: float) -> list[float]:
    """Quaternion (w, x, y, z) of a rotation by ``angle`` about the world y axis."""
    return [math.cos(angle / 2.0), 0.0, math.sin(angle / 2.0), 0.0]
