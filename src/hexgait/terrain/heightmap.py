"""``heightmap:FILE.csv`` or ``heightmap:FILE.png:MAX_M``: a user's heightfield, from a CSV of altitudes in metres
(one grid row per line, the first line the +y edge, as in a picture) or a grayscale PNG whose white is MAX_M."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np

from hexgait.terrain.base import Terrain, TerrainError, TerrainKind, length

MAX_ALTITUDE = 10.0  # m about the start: a robot a few decimetres tall walks nothing higher; beyond it, wrong units


class Heightmap(TerrainKind):
    name = "heightmap"
    syntax = "heightmap:FILE.csv|FILE.png[:MAX_M]"
    meaning = "a heightfield from a CSV of altitudes in metres, or a grayscale PNG whose white is MAX_M"

    def parse(self, spec: str, args: list[str], grid_spacing: float) -> Terrain:
        if len(args) not in (1, 2):
            raise self.usage_error(spec)
        path = Path(args[0])
        if path.is_dir():
            raise TerrainError(f"terrain {spec!r}: heightmap file {str(path)!r} is a directory")
        if not path.is_file():
            raise TerrainError(f"terrain {spec!r}: heightmap file {str(path)!r} does not exist")
        suffix = path.suffix.lower()
        if suffix == ".png":
            if len(args) != 2:
                raise TerrainError(
                    f"terrain {spec!r}: a PNG heightmap needs its white altitude, heightmap:FILE.png:MAX_M"
                )
            scale = length(args[1], "maximum altitude", spec, (0.0, 1.0))
            heights = _png_gray(path, spec) * scale
        elif suffix == ".csv":
            if len(args) != 1:
                raise TerrainError(f"terrain {spec!r}: a CSV heightmap is in metres already; drop the :MAX_M")
            try:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")  # NumPy warns of an empty file: refused just below
                    heights = np.loadtxt(path, delimiter=",", ndmin=2)
            except ValueError as exc:
                raise TerrainError(f"terrain {spec!r}: {path} is not a CSV of numbers: {exc}") from None
            if heights.size == 0:
                raise TerrainError(f"terrain {spec!r}: {path} is empty; give a CSV of altitudes in metres")
        else:
            raise TerrainError(
                f"terrain {spec!r}: heightmap must be a .csv or .png file, not {suffix or 'no suffix'!r}"
            )
        if heights.shape[0] < 2 or heights.shape[1] < 2 or not np.all(np.isfinite(heights)):
            raise TerrainError(f"terrain {spec!r}: need a grid of at least 2 × 2 finite altitudes, got {heights.shape}")
        if np.abs(heights).max() > MAX_ALTITUDE:
            raise TerrainError(
                f"terrain {spec!r}: altitudes up to {np.abs(heights).max():g} m; they must lie within "
                f"±{MAX_ALTITUDE:g} m of the start (check the units are metres)"
            )
        return Terrain(spec=spec, heights=heights[::-1].copy(), grid_spacing=grid_spacing)


def _png_gray(path: Path, spec: str) -> np.ndarray:
    from matplotlib import image  # only for PNG heightmaps

    try:
        pixels = image.imread(path)
    except (OSError, SyntaxError, ValueError) as exc:  # Pillow's errors for an empty, corrupt or truncated file
        raise TerrainError(f"terrain {spec!r}: {path} is not a readable PNG image ({exc})") from None
    if pixels.ndim == 3:
        pixels = pixels[..., :3].mean(axis=-1)
    return np.asarray(pixels, dtype=float)
