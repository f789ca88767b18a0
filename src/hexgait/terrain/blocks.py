"""``blocks:MAX_M:SIZE_M[:SEED]``: a step field of random blocks: a square of square SIZE_M blocks centred on the
origin, side by side, each flat-topped with vertical sides and of a height uniform in [0, MAX_M], seeded."""

from __future__ import annotations

import math

import numpy as np

from hexgait.terrain.base import PATCH_EXTENT, Terrain, TerrainKind, length, seed

SIZES = (0.05, 1.0)  # m: the blocks' allowed side; smaller, the field has over 6400 blocks to collide with


class Blocks(TerrainKind):
    name = "blocks"
    syntax = "blocks:MAX_M:SIZE_M[:SEED]"
    meaning = (
        "a 4 m square (or a little more: whole blocks) of SIZE_M square blocks with vertical sides, each of a "
        "height uniform in [0, MAX_M], seeded (default 0); exact boxes, whatever the grid spacing"
    )

    def parse(self, spec: str, args: list[str], grid_spacing: float) -> Terrain:
        if len(args) not in (2, 3):
            raise self.usage_error(spec)
        max_height = length(args[0], "maximum height", spec, (0.0, 1.0))
        size = length(args[1], "block size", spec, SIZES, closed=True)
        rng = np.random.default_rng(seed(args[2], spec) if len(args) == 3 else 0)
        count = math.ceil(PATCH_EXTENT / size - 1e-9)  # blocks along each side
        heights = rng.uniform(0.0, max_height, size=(count, count))  # (rows along y, columns along x)
        edges = (np.arange(count + 1) - count / 2) * size  # shared by neighbours: no crack between them
        y0, x0 = np.meshgrid(edges[:-1], edges[:-1], indexing="ij")
        y1, x1 = np.meshgrid(edges[1:], edges[1:], indexing="ij")
        lower = np.stack([x0, y0, np.zeros_like(x0)], axis=-1)
        upper = np.stack([x1, y1, heights], axis=-1)
        return Terrain(spec=spec, grid_spacing=grid_spacing, boxes=np.stack([lower, upper], axis=-2).reshape(-1, 2, 3))
