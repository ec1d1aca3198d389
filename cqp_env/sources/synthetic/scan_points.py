"""The laser's incidence cosines and its returns' points in compiled passes (numba): the float32 operations of the
numpy einsum, products and rounding in `world._scan` they replace, in their order (tests/test_synthetic_kernels.py)."""
from __future__ import annotations

import numba
import numpy as np


@numba.njit(cache=True, nogil=True)
def incidence(normal, directions, sel):
    """|normal · direction| of the rays `sel`, summed as np.einsum sums three products: onto a zero, from the first."""
    out = np.empty(len(sel), normal.dtype)
    zero = normal.dtype.type(0)
    for k in range(len(sel)):
        i = sel[k]
        out[k] = abs(zero + normal[i, 0] * directions[i, 0] + normal[i, 1] * directions[i, 1]
                     + normal[i, 2] * directions[i, 2])
    return out


@numba.njit(cache=True, nogil=True)
def scan_points(directions, sel, measured, intensity, hundred):
    """Points (K×4 float32): the Velodyne-frame `directions` of the rays `sel` times their `measured` range, and the
    intensity clipped to [0, 1] (NaN and -0.0 pass, as in np.clip) and rounded to `hundred`ths as np.round does."""
    points = np.empty((len(sel), 4), np.float32)
    zero, one = intensity.dtype.type(0), intensity.dtype.type(1)
    for k in range(len(sel)):
        i = sel[k]
        for c in range(3):
            points[k, c] = directions[i, c] * measured[k]
        x = intensity[k]
        x = zero if x < zero else x
        x = one if x > one else x
        points[k, 3] = np.rint(x * hundred) / hundred
    return points
