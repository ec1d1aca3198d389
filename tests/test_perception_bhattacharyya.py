"""The compiled Bhattacharyya distances (cqp_env.perception.bhattacharyya) against the numpy form they replaced,
kept here as the reference: numpy's pairwise sums and the graph's dissimilarities the same bit for bit."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from cqp_env.perception.bhattacharyya import pairwise_sum, row_bhattacharyya
from cqp_env.perception.features import FEATURE_LAYOUT, superpixel_features
from cqp_env.perception.graph import build_graph, graph_layout
from cqp_env.perception.superpixels import slic_superpixels, superpixel_centroids, superpixel_sizes

DATA = Path(__file__).resolve().parents[1] / ".." / "shared" / "data"


def numpy_bhattacharyya(a, b):
    """graph.bhattacharyya as it was: both rows of every edge gathered as float64, row-wise numpy sums."""
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    norm = np.sqrt(a.sum(-1) * b.sum(-1))
    overlap = np.sqrt(a * b).sum(-1)
    coefficient = np.divide(overlap, norm, out=np.zeros_like(overlap), where=norm > 0)
    return np.sqrt(np.clip(1.0 - coefficient, 0.0, 1.0))


@pytest.mark.parametrize("n", [0, 1, 7, 8, 9, 16, 127, 128, 129, 150, 247, 248])
def test_pairwise_sum_is_numpys(n):
    values = np.random.default_rng(n).random(n + 3) ** 5
    assert pairwise_sum(values, 3, n) == values[3:].sum()


def test_pairwise_sum_refuses_what_it_cannot_halve_once():
    with pytest.raises(ValueError, match="MOST"):
        pairwise_sum(np.ones(300), 0, 249)


@pytest.mark.parametrize("bins", [1, 7, 50, 150, 248])
def test_distances_are_the_numpy_ones_on_random_histograms(bins):
    rng = np.random.default_rng(bins)
    histograms = (rng.random((300, bins)) ** 4).astype(np.float32)
    histograms[3] = 0  # an empty row
    histograms[4, : bins // 2] = 0
    edges = rng.integers(0, 300, (2000, 2))
    edges[:3] = [(3, 3), (3, 5), (5, 5)]
    first, second = edges[:, 0], edges[:, 1]
    expected = numpy_bhattacharyya(histograms[first], histograms[second])
    assert row_bhattacharyya(histograms, first, second).tobytes() == expected.tobytes()


def test_dissimilarities_are_the_numpy_ones_on_a_real_frame():
    from cqp_env.sources import open_source

    folder = DATA / "kitti_object_000008"
    if not folder.exists():
        pytest.skip(f"{folder}: the real KITTI object frame is absent")
    image = open_source(str(folder)).frame(0).image
    superpixels, m = slic_superpixels(image)
    centroids, size = superpixel_centroids(superpixels, m), superpixel_sizes(superpixels, m)
    features = superpixel_features(image, superpixels, m, centroids, size)
    edges, mean_colour, zeta = graph_layout(image, superpixels, m, centroids, size)
    histograms = features[:, FEATURE_LAYOUT["hsv_hist"]]  # a strided float32 view, as build_graph passes it
    texture = numpy_bhattacharyya(histograms[edges[:, 0]], histograms[edges[:, 1]])
    colour = np.linalg.norm(mean_colour[edges[:, 0]] - mean_colour[edges[:, 1]], axis=1) / np.sqrt(5.0)
    location = np.linalg.norm(centroids[edges[:, 0]] - centroids[edges[:, 1]], axis=1) / np.hypot(*image.shape[:2])
    expected = np.clip((colour + location + texture) / 3.0, 0.0, 1.0)
    _, dis, _ = build_graph(image, superpixels, m, centroids, size, features, layout=(edges, mean_colour, zeta))
    assert dis.tobytes() == expected.tobytes()
