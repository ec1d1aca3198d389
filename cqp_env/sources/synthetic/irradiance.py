"""Diffuse light of surface hits and its haze, in compiled passes over the pixels (numba): the float32 operations of
the numpy forms in `shading` they replace, in their order (tests/test_synthetic_kernels.py holds them to it)."""
from __future__ import annotations

import numba
import numpy as np


@numba.njit(cache=True, nogil=True)
def diffuse_light(albedo, normal, sun, sky_light, sun_direction, sun_rgb, ambient_rgb, bounce):
    """Albedo (N×3) times the light on each hit: the sun (times its visibility `sun`) on what faces it, the sky's
    light (times `sky_light`) by its view factor (1 + up) / 2 and the ground's `bounce` by (1 − up) / 2."""
    out = np.empty((len(normal), 3), np.float32)
    half = np.float32(0.5)
    for n in range(len(normal)):
        cos_sun = normal[n, 0] * sun_direction[0] + normal[n, 1] * sun_direction[1] + normal[n, 2] * sun_direction[2]
        if not (cos_sun > 0 or np.isnan(cos_sun)):  # np.maximum(x, 0): -0.0 becomes +0.0, NaN stays
            cos_sun = np.float32(0)
        cos_sun = cos_sun * sun[n]
        up = normal[n, 2]
        sky_view = (half + half * up) * sky_light[n]
        ground_view = half - half * up
        for k in range(3):
            out[n, k] = (cos_sun * sun_rgb[k] + sky_view * ambient_rgb[k] + ground_view * bounce[k]) * albedo[n, k]
    return out


@numba.njit(cache=True, nogil=True)
def hazed(colour, transmission, horizon):
    """colour (N×3) blended towards `horizon` by `transmission` (N), in place: (colour − horizon)·t + horizon."""
    for n in range(len(colour)):
        for k in range(3):
            colour[n, k] = (colour[n, k] - horizon[k]) * transmission[n] + horizon[k]
    return colour
