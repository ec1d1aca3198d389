"""Connected components of a point cloud's radius graph (points linked when closer than r), by union-find over
a grid of r-sized cells (numba).

The radius graph of a laser scan's ~12k non-ground points has ~600k edges; listing them (cKDTree.query_pairs)
and building a sparse graph took most of the clusters' time. Here each point meets only the points of its
own and the neighbouring cells, and a pair already joined is not measured. A pair is an edge when its
squared distance, summed x, y, z in float64, is ≤ r², as cKDTree.query_pairs decides it, so the components
are the same.
"""
from __future__ import annotations

import numba
import numpy as np


def radius_components(xyz: np.ndarray, radius: float) -> np.ndarray:
    """Component id per point (N×3 float64, finite), numbered in order of each component's first point."""
    n = len(xyz)
    if n == 0:
        return np.zeros(0, np.int64)
    # cells a little wider than r, so that rounding cannot put two points within r two cells apart
    cell = np.floor((xyz - xyz.min(axis=0)) / (radius * (1 + 1e-9))).astype(np.int64)
    extent = cell.max(axis=0) + 3  # a margin of one cell on each side, so that a neighbour's key never wraps
    key = ((cell[:, 0] + 1) * extent[1] + cell[:, 1] + 1) * extent[2] + cell[:, 2] + 1
    order = np.argsort(key, kind="stable")
    keys, starts = np.unique(key[order], return_index=True)
    offsets = np.array([(dx * extent[1] + dy) * extent[2] + dz
                        for dx in (-1, 0, 1) for dy in (-1, 0, 1) for dz in (-1, 0, 1)], np.int64)
    forward = offsets[offsets > 0]  # the 13 neighbours of larger key: each pair of cells is met once
    wanted = keys[:, None] + forward[None, :]
    found = np.minimum(np.searchsorted(keys, wanted), len(keys) - 1)
    neighbours = np.where(keys[found] == wanted, found, -1)
    sorted_component = _components(np.ascontiguousarray(xyz[order]), float(radius) * float(radius),
                                   np.append(starts, n), neighbours)
    component = np.empty(n, np.int64)
    component[order] = sorted_component
    # numbered in order of each component's first point, as scipy's connected_components numbers them
    _, first, inverse = np.unique(component, return_index=True, return_inverse=True)
    return np.argsort(np.argsort(first))[inverse]


@numba.njit(cache=True, nogil=True)
def _root(parent, i):
    while parent[i] != i:
        parent[i] = parent[parent[i]]  # path halving
        i = parent[i]
    return i


@numba.njit(cache=True, nogil=True)
def _components(xyz, squared_radius, starts, neighbours):
    """Union-find over the pairs of each cell and of each cell with its neighbours (points sorted by cell):
    a root per point."""
    n = len(xyz)
    parent = np.arange(n)
    for c in range(len(starts) - 1):
        for a in range(starts[c], starts[c + 1]):
            for b in range(a + 1, starts[c + 1]):
                _link(xyz, parent, a, b, squared_radius)
            for other in neighbours[c]:
                if other >= 0:
                    for b in range(starts[other], starts[other + 1]):
                        _link(xyz, parent, a, b, squared_radius)
    for i in range(n):
        parent[i] = _root(parent, i)
    return parent


@numba.njit(cache=True, nogil=True)
def _link(xyz, parent, i, j, squared_radius):
    """Join the sets of points i and j when they are apart and the points are within the radius."""
    ri, rj = _root(parent, i), _root(parent, j)
    if ri == rj:
        return
    d = 0.0
    for k in range(3):
        diff = xyz[i, k] - xyz[j, k]
        d += diff * diff
    if d <= squared_radius:
        if ri < rj:
            parent[rj] = ri
        else:
            parent[ri] = rj
