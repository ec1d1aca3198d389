"""The CRF graph of §3.3.5: edges between superpixels whose centroids are closer than ζ (Eq. 3.2) and
their dissimilarity dis(i, j) of Eq. 3.3 with the Bhattacharyya distance of Eq. 3.4.

Mean colour mc(i) is the superpixel's mean in the HSV cone (s·cos h, s·sin h, v), which averages hue
without a wrap-around; θ_c = √5 is the largest distance between two points of that cone. θ_l is the
image diagonal; cl(i) is the superpixel's HSV histogram (FEATURE_LAYOUT["hsv_hist"]).
"""
from __future__ import annotations

import cv2
import numpy as np
from scipy.spatial import cKDTree

from cqp_env.perception.features import FEATURE_LAYOUT
# the compiled loops (numba: pixel sums, neighbour pairs, Bhattacharyya distances) are imported inside the functions that use them:
# numba takes a second to load and `cqp-env --help` must not pay for it

HSV_CONE_DIAMETER = np.sqrt(5.0)  # θ_c: from (1, 0, 1) to (−1, 0, 0) in the (s cos h, s sin h, v) cone
HUE_COS, HUE_SIN = np.cos(np.arange(256) * (np.pi / 90.0)), np.sin(np.arange(256) * (np.pi / 90.0))  # 8-bit hue = degrees / 2


def neighbour_threshold(centroids, neighbours=10.0):
    """ζ such that the centroid graph's mean degree is as close as possible to `neighbours`."""
    from cqp_env.perception.neighbour_pairs import first_listed

    m = len(centroids)
    if neighbours <= 0:
        raise ValueError(f"neighbours must be > 0, got {neighbours}")
    if m < 2:
        return 0.0
    k = min(m - 1, int(np.ceil(2 * neighbours)) + 1)
    distance, index = cKDTree(centroids).query(centroids, k=k + 1)
    pair_distance = np.sort(distance[:, 1:][first_listed(np.ascontiguousarray(index[:, 1:]))])  # each pair once
    wanted = int(np.clip(round(neighbours * m / 2), 1, len(pair_distance)))
    upper = pair_distance[wanted] if wanted < len(pair_distance) else pair_distance[-1] + 1.0
    return float(0.5 * (pair_distance[wanted - 1] + upper))


def neighbour_edges(centroids, zeta):
    """All pairs (i < j) with centroid distance < ζ (Eq. 3.2), E×2 int64 sorted lexicographically."""
    pairs = cKDTree(centroids).query_pairs(zeta, output_type="ndarray")
    pairs = np.sort(pairs.astype(np.int64), axis=1).reshape(-1, 2)
    return pairs[np.lexsort((pairs[:, 1], pairs[:, 0]))]


def hsv_cone_means(image, superpixels, m, size):
    """Mean (s cos h, s sin h, v) of each superpixel, m×3 with s, v in [0, 1] (the sums in raster order, as
    np.bincount takes them, in one compiled pass)."""
    from cqp_env.perception.pixel_sums import cone_sums

    hsv = cv2.cvtColor(image, cv2.COLOR_RGB2HSV)
    return cone_sums(superpixels, hsv, HUE_COS, HUE_SIN, m) / np.maximum(size, 1)[:, None]


def dissimilarity(edges, mean_colour, centroids, histograms, diagonal):
    """dis(i, j) of Eq. 3.3 for every edge, clipped to [0, 1]: mean of the three normalised distances."""
    from cqp_env.perception.bhattacharyya import row_bhattacharyya

    i, j = edges[:, 0], edges[:, 1]
    colour = np.linalg.norm(mean_colour[i] - mean_colour[j], axis=1) / HSV_CONE_DIAMETER
    location = np.linalg.norm(centroids[i] - centroids[j], axis=1) / diagonal
    texture = row_bhattacharyya(histograms, i, j)
    return np.clip((colour + location + texture) / 3.0, 0.0, 1.0)


def graph_layout(image, superpixels, m, centroids, size, neighbours=10.0, zeta=None):
    """The graph's parts that need no features: (edges E×2 of Eq. 3.2, mean HSV-cone colour m×3, the ζ used)."""
    if zeta is None:
        zeta = neighbour_threshold(centroids, neighbours)
    elif zeta <= 0:
        raise ValueError(f"zeta must be > 0, got {zeta}")
    return neighbour_edges(centroids, zeta), hsv_cone_means(image, superpixels, m, size), zeta


def build_graph(image, superpixels, m, centroids, size, features, neighbours=10.0, zeta=None, layout=None):
    """Edges (E×2, i < j), dis (E,) in [0, 1] and the ζ used, for one frame's superpixels (`layout`: the
    frame's graph_layout, when it was computed beforehand)."""
    edges, mean_colour, zeta = layout or graph_layout(image, superpixels, m, centroids, size, neighbours, zeta)
    height, width = superpixels.shape
    dis = dissimilarity(edges, mean_colour, centroids, features[:, FEATURE_LAYOUT["hsv_hist"]], np.hypot(height, width))
    return edges, dis, zeta
