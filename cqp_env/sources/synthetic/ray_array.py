"""The N×6 float32 ray array open3d casts, packed in one compiled pass (numba): numpy's two strided assignments into
its halves cost several times more."""
from __future__ import annotations

import numba
import numpy as np


def ray_array(origins, directions):
    """Rays (N×6 float32: origin, direction) of origins (N×3, or 3 shared by all) and directions (N×3)."""
    return _packed(np.asarray(origins, np.float32).reshape(-1, 3), directions)


@numba.njit(cache=True, nogil=True)
def _packed(origins, directions):
    rays = np.empty((len(directions), 6), np.float32)
    shared = len(origins) == 1
    for n in range(len(directions)):
        o = 0 if shared else n
        for i in range(3):
            rays[n, i] = origins[o, i]
            rays[n, 3 + i] = directions[n, i]
    return rays
