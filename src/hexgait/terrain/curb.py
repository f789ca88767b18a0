"""``curb:HEIGHT_M[:DISTANCE_M]``: a single step up of HEIGHT_M with a vertical edge DISTANCE_M ahead of the start
(along +x), across the whole patch; the robot starts on the floor before it."""

from __future__ import annotations

import numpy as np

from hexgait.terrain.base import PATCH_EXTENT, Terrain, TerrainKind, edge_distance, length


class Curb(TerrainKind):
    name = "curb"
    syntax = "curb:HEIGHT_M[:DISTANCE_M]"
    meaning = (
        "a step up of HEIGHT_M across a 4 m square, its vertical edge DISTANCE_M ahead of the start along +x "
        "(default 0.4 m, up to 1.5 m); exact, whatever the grid spacing"
    )

    def parse(self, spec: str, args: list[str], grid_spacing: float) -> Terrain:
        if len(args) not in (1, 2):
            raise self.usage_error(spec)
        height = length(args[0], "curb height", spec, (0.0, 1.0))
        distance, half = edge_distance(args, 1, spec), PATCH_EXTENT / 2
        boxes = np.array([[[distance, -half, 0.0], [half, half, height]]])
        return Terrain(spec=spec, grid_spacing=grid_spacing, boxes=boxes)
