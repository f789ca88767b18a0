"""``stairs:RISE_M:TREAD_M[:DISTANCE_M]``: a staircase up along +x, across the whole patch: its first edge
DISTANCE_M ahead of the start, then a step up of RISE_M every TREAD_M, the last one running to the patch's far
edge; vertical edges. The robot starts on the floor before it."""

from __future__ import annotations

import math

import numpy as np

from hexgait.terrain.base import PATCH_EXTENT, Terrain, TerrainError, TerrainKind, edge_distance, length

TREADS = (0.05, 1.0)  # m: a tread's allowed depth; shallower, a foot ball (30 mm) barely fits on a step


class Stairs(TerrainKind):
    name = "stairs"
    syntax = "stairs:RISE_M:TREAD_M[:DISTANCE_M]"
    meaning = (
        "a staircase up along +x across a 4 m square: steps of RISE_M every TREAD_M, the first edge DISTANCE_M "
        "ahead of the start (default 0.4 m, up to 1.5 m), the last step (a tread or longer) to the far edge; exact, "
        "whatever the grid spacing"
    )

    def parse(self, spec: str, args: list[str], grid_spacing: float) -> Terrain:
        if len(args) not in (2, 3):
            raise self.usage_error(spec)
        rise = length(args[0], "rise", spec, (0.0, 1.0))
        tread = length(args[1], "tread", spec, TREADS, closed=True)
        distance, half = edge_distance(args, 2, spec), PATCH_EXTENT / 2
        if tread > half - distance + 1e-9:
            raise TerrainError(
                f"terrain {spec!r}: tread {tread} m is deeper than the {half - distance:g} m of patch beyond the "
                f"first edge, {distance:g} m ahead"
            )
        count = math.floor((half - distance) / tread + 1e-9)
        starts = distance + tread * np.arange(count)
        ends = np.append(starts[1:], half)  # the last step, a tread or longer, runs to the far edge
        lower = np.stack([starts, np.full(count, -half), np.zeros(count)], axis=-1)
        upper = np.stack([ends, np.full(count, half), rise * np.arange(1, count + 1)], axis=-1)
        return Terrain(spec=spec, grid_spacing=grid_spacing, boxes=np.stack([lower, upper], axis=-2))
