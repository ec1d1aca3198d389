"""Euclidean cluster extraction of laser points (Algorithm 4): laser segments for the CQP constraints (§3.3.4).

Two points share a cluster when a chain of points links them with every step shorter than the radius
d_n; that is the connected components of the KD-tree radius graph, which is exactly what the queue
growing of Algorithm 4 computes. Clusters with fewer points than `min_points` are dropped as noise.
"""
from __future__ import annotations

import numpy as np
# the union-find (numba) is imported inside euclidean_clusters: numba takes a second to load and `cqp-env --help`
# must not pay for it


def euclidean_clusters(xyz: np.ndarray, radius: float = 0.5, min_points: int = 150) -> np.ndarray:
    """Cluster id per point (0..K−1, largest cluster first, ties to the one with the earlier first point), −1 for
    points of clusters with < min_points points.

    Exact single-linkage at `radius`: the connected components of the radius graph
    (cqp_env.perception.radius_graph, union-find over a grid; memory follows the points, not their pairs).
    """
    from cqp_env.perception.radius_graph import radius_components

    xyz = np.asarray(xyz, dtype=np.float64)
    if xyz.ndim != 2 or xyz.shape[1] < 3:
        raise ValueError(f"euclidean_clusters: xyz must be N×3 (or N×4), got shape {xyz.shape}")
    if not radius > 0:
        raise ValueError(f"euclidean_clusters: radius must be > 0, got {radius!r}")
    if min_points < 1:
        raise ValueError(f"euclidean_clusters: min_points must be ≥ 1, got {min_points!r}")
    xyz = np.ascontiguousarray(xyz[:, :3])
    if len(xyz) == 0:
        return np.zeros(0, dtype=np.int64)
    if not np.all(np.isfinite(xyz)):
        raise ValueError(f"euclidean_clusters: xyz has {int((~np.isfinite(xyz)).any(1).sum())} non-finite points")
    component = radius_components(xyz, radius)
    counts = np.bincount(component)
    kept = np.flatnonzero(counts >= min_points)
    kept = kept[np.argsort(-counts[kept], kind="stable")]
    relabel = np.full(len(counts), -1, dtype=np.int64)
    relabel[kept] = np.arange(len(kept))
    return relabel[component]
