"""``slope:DEG``: a plane inclined by DEG degrees, rising along +x (the paper's Sec. 4.4)."""

from __future__ import annotations

import math

from hexgait.terrain.base import Terrain, TerrainError, TerrainKind, number


class Slope(TerrainKind):
    name = "slope"
    syntax = "slope:DEG"
    meaning = "a plane inclined by DEG degrees, rising along +x; the robot starts facing uphill"

    def parse(self, spec: str, args: list[str], grid_spacing: float) -> Terrain:
        if len(args) != 1:
            raise self.usage_error(spec)
        degrees = number(args[0], "slope angle", spec)
        if not 0.0 <= degrees < 90.0:
            raise TerrainError(f"terrain {spec!r}: slope angle {degrees}° must be in [0, 90)")
        return Terrain(spec=spec, slope=math.radians(degrees))
