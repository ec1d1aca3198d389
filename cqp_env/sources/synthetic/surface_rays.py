"""Rays leaving surface hits (shadow rays towards the sun, sky-cover rays upwards), built in one compiled pass
(numba) from the hits they leave: what gathering, offsetting and stacking with numpy gave, bit for bit."""
from __future__ import annotations

import numba
import numpy as np


@numba.njit(cache=True, nogil=True)
def surface_rays(position, normal, index, direction, bias):
    """Rays (K×6 float32: origin, direction) from the hits `index` (K) of N: each from its position moved `bias`
    along its normal (position + normal·bias), all towards `direction` (3,)."""
    rays = np.empty((len(index), 6), np.float32)
    for k in range(len(index)):
        n = index[k]
        for i in range(3):
            rays[k, i] = position[n, i] + normal[n, i] * bias
            rays[k, 3 + i] = direction[i]
    return rays
