"""``flat``: a horizontal plane."""

from __future__ import annotations

from hexgait.terrain.base import Terrain, TerrainKind


class Flat(TerrainKind):
    name = "flat"
    syntax = "flat"
    meaning = "a horizontal plane"

    def parse(self, spec: str, args: list[str], grid_spacing: float) -> Terrain:
        if args:
            raise self.usage_error(spec)
        return Terrain(spec=spec)
