"""The ground the robot walks on, written as a short string (the ``--terrain`` option), ``NAME[:ARG…]``: one module
per kind, registered in :mod:`hexgait.terrain.registry`. Heightfields are square grids ``grid_spacing`` metres
apart, centred on the world origin, where the robot starts; kinds with sharp edges (blocks, a curb, stairs) are
boxes with vertical sides on the horizontal floor, exact whatever the grid spacing."""

from hexgait.terrain.base import DEFAULT_GRID_SPACING, Terrain, TerrainError
from hexgait.terrain.registry import TERRAIN_KINDS, parse_terrain, terrain_syntax

__all__ = ["DEFAULT_GRID_SPACING", "TERRAIN_KINDS", "Terrain", "TerrainError", "parse_terrain", "terrain_syntax"]
