"""The terrain kinds `--terrain` knows: a new kind is one module and one line here."""

from __future__ import annotations

import math

from hexgait.terrain.base import DEFAULT_GRID_SPACING, Terrain, TerrainError, TerrainKind
from hexgait.terrain.blocks import Blocks
from hexgait.terrain.curb import Curb
from hexgait.terrain.flat import Flat
from hexgait.terrain.heightmap import Heightmap
from hexgait.terrain.rocks import Rocks
from hexgait.terrain.rough import Rough
from hexgait.terrain.slope import Slope
from hexgait.terrain.stairs import Stairs

TERRAIN_KINDS: dict[str, TerrainKind] = {
    kind.name: kind for kind in (Flat(), Slope(), Rough(), Heightmap(), Rocks(), Blocks(), Curb(), Stairs())
}


def terrain_syntax() -> str:
    """Every kind's syntax, for help texts: ``flat | slope:DEG | …``."""
    return " | ".join(kind.syntax for kind in TERRAIN_KINDS.values())


def parse_terrain(text: str, grid_spacing: float = DEFAULT_GRID_SPACING) -> Terrain:
    """A :class:`Terrain` from its string form, ``NAME[:ARG…]``."""
    if not (math.isfinite(grid_spacing) and 0.005 <= grid_spacing <= 1.0):
        raise TerrainError(f"grid spacing {grid_spacing} m: must be between 0.005 and 1 m")
    name, _, rest = text.strip().partition(":")
    if name not in TERRAIN_KINDS:
        raise TerrainError(f"terrain {text!r} is not valid; use {terrain_syntax()}")
    return TERRAIN_KINDS[name].parse(text, rest.split(":") if rest else [], grid_spacing)
