"""Covariance of each laser point's neighbours in one compiled pass (numba), for laser_geometry.local_shape.

numpy gathered the neighbours (N×k×3), centred them and took einsum("nki,nkj->nij"), four N×k×3 temporaries;
here each point's neighbours are read in place with the same float64 operations in the same order (sums
over the neighbours in their order, the absent ones counted as zeros), so the covariances are the same bits;
tests/test_perception_neighbour_covariance.py holds them to the numpy form.
"""
from __future__ import annotations

import numba
import numpy as np


@numba.njit(cache=True, nogil=True)
def neighbour_covariances(xyz, distance, index):
    """(N×3×3 covariances, N neighbour counts) of the points whose k neighbours cKDTree.query gave (`distance`,
    `index` N×k; an infinite distance is no neighbour), each over its found neighbours about their mean."""
    n, k = index.shape
    covariance = np.empty((n, 3, 3))
    count = np.zeros(n, np.int64)
    near = np.empty((k, 3))
    centre = np.empty(3)
    for p in range(n):
        for a in range(k):
            found = np.isfinite(distance[p, a])
            count[p] += found
            for d in range(3):
                near[a, d] = xyz[index[p, a], d] if found else 0.0
        for d in range(3):
            total = 0.0
            for a in range(k):
                total += near[a, d]
            centre[d] = total / count[p]
        for a in range(k):
            weight = 1.0 if np.isfinite(distance[p, a]) else 0.0
            for d in range(3):
                near[a, d] = (near[a, d] - centre[d]) * weight
        for i in range(3):
            for j in range(3):
                total = 0.0
                for a in range(k):
                    total += near[a, i] * near[a, j]
                covariance[p, i, j] = total / count[p]
    return covariance, count
