"""Rays leaving surface hits (shadow rays towards the sun, sky-cover rays upwards), built in one compiled pass
(numba) from the rays that hit: what the hit positions, gathering, offsetting and stacking with numpy gave, bit for bit."""
from __future__ import annotations

import numba
import numpy as np


@numba.njit(cache=True, nogil=True)
def surface_rays(origin, directions, distance, normal, index, direction, bias):
    """Rays (K×6 float32: origin, direction) from the hits `index` (K) of N rays from `origin` (3,) along
    `directions` (N×3) at `distance` (N): each from its position (origin + direction·distance) moved `bias` along
    its normal (position + normal·bias), all towards `direction` (3,)."""
    rays = np.empty((len(index), 6), np.float32)
    for k in range(len(index)):
        n = index[k]
        for i in range(3):
            position = origin[i] + directions[n, i] * distance[n]
            rays[k, i] = position + normal[n, i] * bias
            rays[k, 3 + i] = direction[i]
    return rays
