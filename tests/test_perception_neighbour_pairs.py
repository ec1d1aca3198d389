"""The compiled first listing of neighbour pairs (cqp_env.perception.neighbour_pairs) against the np.unique form
it replaced in graph.neighbour_threshold, kept here as the reference: the same pairs, so the same ζ bit for bit."""
from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial import cKDTree

from cqp_env.perception.graph import neighbour_threshold
from cqp_env.perception.neighbour_pairs import first_listed


def unique_first(index):
    """The pairs as neighbour_threshold kept them: np.unique's first index of each unordered pair's key."""
    m, k = index.shape
    source, target = np.repeat(np.arange(m), k), index.ravel()
    _, first = np.unique(np.minimum(source, target) * m + np.maximum(source, target), return_index=True)
    kept = np.zeros(m * k, bool)
    kept[first] = True
    return kept.reshape(m, k)


def clouds():
    rng = np.random.default_rng(0)
    lattice = np.stack(np.meshgrid(np.arange(30), np.arange(20)), -1).reshape(-1, 2) * 15.0  # ties everywhere
    repeated = rng.uniform(0, 100, (300, 2))
    repeated[:40] = repeated[40:80]  # coincident centroids: self not always listed first
    return [rng.uniform(0, 1242, (1600, 2)), lattice, repeated, rng.uniform(0, 10, (5, 2))]


@pytest.mark.parametrize("cloud", range(4))
@pytest.mark.parametrize("neighbours", [10.0, 3.0, 1.0])
def test_pairs_and_zeta_are_the_unique_forms(cloud, neighbours):
    centroids = clouds()[cloud]
    m = len(centroids)
    k = min(m - 1, int(np.ceil(2 * neighbours)) + 1)
    index = np.ascontiguousarray(cKDTree(centroids).query(centroids, k=k + 1)[1][:, 1:])
    np.testing.assert_array_equal(first_listed(index), unique_first(index))
    distance, index = cKDTree(centroids).query(centroids, k=k + 1)
    pair_distance = np.sort(distance[:, 1:][unique_first(index[:, 1:])])
    wanted = int(np.clip(round(neighbours * m / 2), 1, len(pair_distance)))
    upper = pair_distance[wanted] if wanted < len(pair_distance) else pair_distance[-1] + 1.0
    assert neighbour_threshold(centroids, neighbours) == float(0.5 * (pair_distance[wanted - 1] + upper))
