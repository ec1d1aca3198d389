"""SLIC superpixels (§3.3.2), the CRF's nodes, and per-superpixel statistics computed with np.bincount."""
from __future__ import annotations

import cv2
import numpy as np
# the compiled kernels (numba: SLIC, pixel sums) are imported inside the functions that use them: numba takes a
# second to load and `cqp-env --help` must not pay for it


def slic_superpixels(image, n_segments=1600, compactness=20.0, sigma=1.0, min_size_factor=0.2, max_num_iter=5):
    """Over-segment an RGB image with SLIC; returns (H×W int32 map with contiguous ids 0..m-1, m).

    OpenCV's SLIC (ximgproc's algorithm SLIC) on the Gaussian-smoothed (σ = `sigma`) 8-bit Lab image, grid
    step √(HW / n_segments), `compactness` as its ruler, `max_num_iter` iterations, then segments smaller than
    `min_size_factor` of the grid cell merged into a neighbour. It runs as cqp_env.perception.slic_kernel,
    which gives cv2.ximgproc's labels bit for bit in about a third of its time (~30 ms on a KITTI frame
    against ~90; scikit-image's `slic` at 10 iterations takes ~300). OpenCV's SLIC has better boundary
    recall and undersegmentation error than scikit-image's on simulated ground truth
    (tests/test_perception_image.py; 10 iterations gain under 1 point of either). It is deterministic.
    """
    from cqp_env.perception.slic_kernel import slic_labels

    image = np.asarray(image)
    if image.ndim != 3 or image.shape[2] != 3 or image.dtype != np.uint8:
        raise ValueError(f"image must be an H×W×3 uint8 RGB array, got {image.shape} {image.dtype}")
    if int(n_segments) < 1:
        raise ValueError(f"n_segments must be ≥ 1, got {n_segments}")
    if compactness <= 0:
        raise ValueError(f"compactness must be > 0, got {compactness}")
    height, width = image.shape[:2]
    step = max(1, int(round(np.sqrt(height * width / int(n_segments)))))
    smooth = cv2.GaussianBlur(image, (0, 0), sigma) if sigma > 0 else image
    lab = cv2.cvtColor(np.ascontiguousarray(smooth), cv2.COLOR_RGB2Lab)
    segments = slic_labels(lab, step, float(compactness), int(max_num_iter), int(round(100 * min_size_factor)))
    # each id's rank among the ids present (as np.unique's inverse, without sorting the 466k pixels)
    present = np.bincount(segments.ravel()) > 0
    rank = (np.cumsum(present) - 1).astype(np.int32)
    return rank[segments], int(np.count_nonzero(present))


def superpixel_sizes(superpixels, m):
    """Pixel count of each superpixel (m,), int64."""
    return np.bincount(superpixels.ravel(), minlength=m)[:m]


def superpixel_centroids(superpixels, m):
    """Centre of mass of each superpixel as (x = column, y = row) in pixels, m×2 float64 (exact integer sums
    in one compiled pass, cqp_env.perception.pixel_sums)."""
    from cqp_env.perception.pixel_sums import position_sums

    count, cols, rows = position_sums(superpixels, m)
    size = np.maximum(count, 1)
    return np.stack([cols / size, rows / size], axis=1)


def superpixel_majority(values, superpixels, m, n_values, ignore=None):
    """Most frequent value 0..n_values-1 in each superpixel and its share of the superpixel's pixels.

    Pixels equal to `ignore` are not counted (but stay in the share's denominator); a superpixel
    with no counted pixel gets −1 and share 0. Returns (majority m int64, share m float64). The counts are
    taken in one compiled pass (cqp_env.perception.pixel_sums).
    """
    from cqp_env.perception.pixel_sums import value_counts

    values = np.asarray(values)
    if values.shape != superpixels.shape:
        raise ValueError(f"values must have the superpixel map's shape {superpixels.shape}, got {np.shape(values)}")
    if values.dtype.kind not in "iu":
        raise ValueError(f"values must be integers, got {values.dtype}")
    try:  # ignore: a value outside every integer type's range when none is ignored
        counts = value_counts(superpixels, values, m, n_values, -2**63 if ignore is None else ignore)
    except ValueError as error:
        counted = values.ravel() if ignore is None else values.ravel()[values.ravel() != ignore]
        bad = (counted < 0) | (counted >= n_values)
        if not bad.any():
            raise ValueError(f"superpixel_majority: {error}") from None
        raise ValueError(f"values must lie in 0..{n_values - 1}" + ("" if ignore is None else f" (or be {ignore})")
                         + f", found {np.unique(counted[bad])[:5].tolist()}") from None
    majority = counts.argmax(1)
    top = counts[np.arange(m), majority]
    majority[top == 0] = -1
    share = top / np.maximum(superpixel_sizes(superpixels, m), 1)
    return majority, share


def boundary_map(labels):
    """Pixels whose label differs from the pixel right of or below them (H×W bool)."""
    labels = np.asarray(labels)
    edge = np.zeros(labels.shape, bool)
    right = labels[:, 1:] != labels[:, :-1]
    down = labels[1:] != labels[:-1]
    edge[:, :-1] |= right
    edge[:, 1:] |= right
    edge[:-1] |= down
    edge[1:] |= down
    return edge


def superpixel_quality(superpixels, truth, tolerance=2, ignore=255):
    """(boundary recall, undersegmentation error) of a superpixel map against a ground-truth label image.

    Boundary recall: share of ground-truth boundary pixels within `tolerance` px of a superpixel boundary.
    Undersegmentation error (Neubert & Protzel 2012): Σ over superpixels of min(pixels inside, pixels
    outside) of each ground-truth region it overlaps, over all labelled pixels. Pixels equal to `ignore`
    are left out of both.
    """
    superpixels, truth = np.asarray(superpixels), np.asarray(truth)
    labelled = truth != ignore
    truth_edge = boundary_map(truth) & labelled
    kernel = np.ones((2 * tolerance + 1, 2 * tolerance + 1), np.uint8)
    near = cv2.dilate(boundary_map(superpixels).astype(np.uint8), kernel).astype(bool)
    recall = float((truth_edge & near).sum() / max(1, truth_edge.sum()))
    m, n_labels = int(superpixels.max()) + 1, int(truth[labelled].max(initial=0)) + 1
    overlap = np.bincount(superpixels[labelled].astype(np.int64) * n_labels + truth[labelled],
                          minlength=m * n_labels).reshape(m, n_labels)
    leak = np.minimum(overlap, overlap.sum(axis=1, keepdims=True) - overlap)
    return recall, float(leak[overlap > 0].sum() / max(1, labelled.sum()))
