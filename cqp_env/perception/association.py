"""Superpixels ↔ projected laser points: v_k (laser hit), the RANSAC-plane flag and the laser segment owning each superpixel."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class LaserAssociation:
    """Per superpixel: `laser_hit` (v_k), `on_ground`, constraint `group` (0..G−1, −1 none) and its laser `points`."""

    laser_hit: np.ndarray
    on_ground: np.ndarray
    group: np.ndarray
    points: np.ndarray


def associate_superpixels(
    superpixels: np.ndarray,
    m: int,
    row: np.ndarray,
    col: np.ndarray,
    ground: np.ndarray,
    cluster: np.ndarray,
    min_points: int = 3,
    min_share: float = 0.5,
) -> LaserAssociation:
    """Associate projected points (pixel row/col, ground flag, cluster id or −1) with the superpixels of `superpixels`.

    A superpixel is on the ground when most of its points are ground-plane points. It belongs to the laser
    segment with the most points on it when those are ≥ `min_points` and ≥ `min_share` of all its points;
    otherwise it stays unconstrained. Segments are renumbered 0..G−1 in order of their cluster ids.
    """
    if not 0 < min_share <= 1:
        raise ValueError(f"associate_superpixels: min_share must lie in (0, 1], got {min_share!r}")
    if min_points < 1:
        raise ValueError(f"associate_superpixels: min_points must be ≥ 1, got {min_points!r}")
    sp = superpixels[row, col].astype(np.int64)
    ground = np.asarray(ground, dtype=bool)
    cluster = np.asarray(cluster, dtype=np.int64)
    points = np.bincount(sp, minlength=m)
    ground_points = np.bincount(sp, weights=ground, minlength=m)
    laser_hit = points > 0
    on_ground = laser_hit & (2 * ground_points > points)

    group = np.full(m, -1, dtype=np.int64)
    best_sp, best_cluster, best_count = majority_cluster(sp, cluster)
    keep = (best_count >= min_points) & (best_count >= min_share * points[best_sp])
    _, compact = np.unique(best_cluster[keep], return_inverse=True)
    group[best_sp[keep]] = compact
    return LaserAssociation(laser_hit, on_ground, group, points)


def majority_cluster(sp: np.ndarray, cluster: np.ndarray):
    """(superpixels, the cluster with most of their points, that count) over the points with a cluster (id ≥ 0);
    `sp` is each point's superpixel. Ties go to the cluster of higher id."""
    clustered = cluster >= 0
    if not clustered.any():
        empty = np.zeros(0, dtype=np.int64)
        return empty, empty, empty
    n_clusters = int(cluster.max()) + 1
    keys, counts = np.unique(sp[clustered] * n_clusters + cluster[clustered], return_counts=True)
    owner_sp, owner_cluster = keys // n_clusters, keys % n_clusters
    # the largest count per superpixel comes last after sorting by (superpixel, count)
    order = np.lexsort((counts, owner_sp))
    last = np.r_[owner_sp[order][1:] != owner_sp[order][:-1], True]
    best = order[last]
    return owner_sp[best], owner_cluster[best], counts[best]
