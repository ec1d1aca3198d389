"""Euclidean cluster extraction of laser points (Algorithm 4): laser segments for the CQP constraints (§3.3.4).

Two points share a cluster when a chain of points links them with every step shorter than the radius
d_n; that is the connected components of the KD-tree radius graph, which is exactly what the queue
growing of Algorithm 4 computes. Clusters with fewer points than `min_points` are dropped as noise.
"""
from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree


def euclidean_clusters(xyz: np.ndarray, radius: float = 0.5, min_points: int = 150,
                       chunk_points: int = 20000) -> np.ndarray:
    """Cluster id per point (0..K−1, largest cluster first), −1 for points of clusters with < min_points points.

    Exact single-linkage at `radius`. Points are taken in slabs of `chunk_points` along x; each slab and the
    points within `radius` beyond it get their cKDTree pairs and local components, which are joined into
    global components (scipy.sparse.csgraph). Memory thus follows the densest slab, not the whole scan;
    time follows the number of point pairs closer than `radius`.
    """
    xyz = np.asarray(xyz, dtype=np.float64)
    if xyz.ndim != 2 or xyz.shape[1] < 3:
        raise ValueError(f"euclidean_clusters: xyz must be N×3 (or N×4), got shape {xyz.shape}")
    if not radius > 0:
        raise ValueError(f"euclidean_clusters: radius must be > 0, got {radius!r}")
    if min_points < 1 or chunk_points < 1:
        raise ValueError(f"euclidean_clusters: min_points and chunk_points must be ≥ 1, got {min_points!r}, {chunk_points!r}")
    xyz = xyz[:, :3]
    n = len(xyz)
    if n == 0:
        return np.zeros(0, dtype=np.int64)
    if not np.all(np.isfinite(xyz)):
        raise ValueError(f"euclidean_clusters: xyz has {int((~np.isfinite(xyz)).any(1).sum())} non-finite points")

    order = np.argsort(xyz[:, 0], kind="stable")
    x_sorted = xyz[order, 0]
    sources, targets = [], []
    for start in range(0, n, chunk_points):
        stop = np.searchsorted(x_sorted, x_sorted[min(start + chunk_points, n) - 1] + radius, side="right")
        members = order[start:stop]  # the slab and every later point that can be within `radius` of it
        pairs = cKDTree(xyz[members]).query_pairs(radius, output_type="ndarray")
        local = coo_matrix((np.ones(len(pairs), np.int8), (pairs[:, 0], pairs[:, 1])), shape=(len(members),) * 2)
        _, component = connected_components(local.tocsr(), directed=True, connection="weak")
        # one star per local component: every member linked to the component's first member
        first = np.full(component.max() + 1, len(members))
        np.minimum.at(first, component, np.arange(len(members)))
        sources.append(members[first[component]])
        targets.append(members)
    sources, targets = np.concatenate(sources), np.concatenate(targets)
    graph = coo_matrix((np.ones(len(sources), np.int8), (sources, targets)), shape=(n, n)).tocsr()
    # weak components of the one-way graph = components of the radius graph, without symmetrising it
    _, component = connected_components(graph, directed=True, connection="weak")
    counts = np.bincount(component)
    kept = np.flatnonzero(counts >= min_points)
    kept = kept[np.argsort(-counts[kept], kind="stable")]
    relabel = np.full(len(counts), -1, dtype=np.int64)
    relabel[kept] = np.arange(len(kept))
    return relabel[component]
