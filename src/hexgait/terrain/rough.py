"""``rough:MAX_M[:SEED]``: the paper's random rough terrain (Sec. 4.5, Fig. 11): a heightfield whose grid altitudes
are uniform in [0, MAX_M], seeded."""

from __future__ import annotations

import numpy as np

from hexgait.terrain.base import PATCH_EXTENT, Terrain, TerrainKind, length, seed


class Rough(TerrainKind):
    name = "rough"
    syntax = "rough:MAX_M[:SEED]"
    meaning = "a 4 m square heightfield whose grid altitudes are uniform in [0, MAX_M], seeded (default 0)"

    def parse(self, spec: str, args: list[str], grid_spacing: float) -> Terrain:
        if len(args) not in (1, 2):
            raise self.usage_error(spec)
        max_height = length(args[0], "maximum altitude", spec, (0.0, 1.0))
        rng = np.random.default_rng(seed(args[1], spec) if len(args) == 2 else 0)
        points = round(PATCH_EXTENT / grid_spacing) + 1
        heights = rng.uniform(0.0, max_height, size=(points, points))
        return Terrain(spec=spec, heights=heights, grid_spacing=grid_spacing)
