"""``rocks:AMPLITUDE_M:CORRELATION_M[:SEED]``: a smoothed rock field, a heightfield of spatially correlated random
altitudes: white noise on the grid convolved with a Gaussian kernel (periodically, through the FFT), then scaled
to span exactly [0, AMPLITUDE_M] over the patch. The kernel's standard deviation is half CORRELATION_M, so that the
field's autocorrelation is exp(−r²/CORRELATION_M²): it falls to 1/e at CORRELATION_M."""

from __future__ import annotations

import math

import numpy as np

from hexgait.terrain.base import PATCH_EXTENT, Terrain, TerrainKind, length, seed

MAX_CORRELATION = PATCH_EXTENT / 4  # m: longer, the patch is a hill or two, not a field of rocks


class Rocks(TerrainKind):
    name = "rocks"
    syntax = "rocks:AMPLITUDE_M:CORRELATION_M[:SEED]"
    meaning = (
        "a 4 m square heightfield of smooth random rocks spanning [0, AMPLITUDE_M]: Gaussian-filtered white noise "
        "whose correlation falls to 1/e at CORRELATION_M (from the grid spacing to 1 m), seeded (default 0)"
    )

    def parse(self, spec: str, args: list[str], grid_spacing: float) -> Terrain:
        if len(args) not in (2, 3):
            raise self.usage_error(spec)
        amplitude = length(args[0], "amplitude", spec, (0.0, 1.0))
        correlation = length(
            args[1],
            "correlation length",
            spec,
            (grid_spacing, MAX_CORRELATION),
            closed=True,
            why=", from the grid spacing (shorter is not smooth) to a quarter of the patch",
        )
        rng = np.random.default_rng(seed(args[2], spec) if len(args) == 3 else 0)
        points = round(PATCH_EXTENT / grid_spacing) + 1
        field = _smoothed(rng.standard_normal((points, points)), correlation / 2, grid_spacing)
        low = field.min()
        heights = (field - low) / (field.max() - low) * amplitude
        return Terrain(spec=spec, heights=heights, grid_spacing=grid_spacing)


def _smoothed(noise: np.ndarray, sigma: float, spacing: float) -> np.ndarray:
    """``noise`` (rows, cols) on a grid ``spacing`` m apart convolved with a periodic Gaussian kernel of standard
    deviation ``sigma`` m: a product with the kernel's transform, exp(−2π²σ²f²), in frequency space."""
    fy = np.fft.fftfreq(noise.shape[0], d=spacing)[:, None]
    fx = np.fft.rfftfreq(noise.shape[1], d=spacing)[None, :]
    kernel = np.exp(-2.0 * (math.pi * sigma) ** 2 * (fx**2 + fy**2))
    return np.fft.irfft2(np.fft.rfft2(noise) * kernel, s=noise.shape)
