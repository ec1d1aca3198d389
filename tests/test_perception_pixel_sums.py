"""The compiled per-superpixel sums (cqp_env.perception.pixel_sums) against the np.bincount forms they replaced,
kept here as the reference: the centroids, the Table 3.1 features and the graph's mean colours the same bit for bit."""
from __future__ import annotations

import cv2
import numpy as np
import pytest

from cqp_env.perception.features import (BOX, MAGNITUDE_MAX, N_BINS, colour_features, rgb_gradients,
                                         texture_features)
from cqp_env.perception.graph import HUE_COS, HUE_SIN, hsv_cone_means
from cqp_env.perception.superpixels import (slic_superpixels, superpixel_centroids, superpixel_majority,
                                            superpixel_sizes)

SQUARES = np.arange(256, dtype=np.float64) ** 2
HSV_CODES = [(np.arange(256) * N_BINS // extent + channel * N_BINS).astype(np.int32)
             for channel, extent in enumerate((180, 256, 256))]


def bincount_texture(image, centroids):
    """texture_features as it was: the boxes' pixels gathered per channel plane and binned by np.bincount."""
    magnitude, angle = rgb_gradients(image)
    half_turn = np.float32(np.pi)
    orientation = np.where(angle >= half_turn, angle - half_turn, angle)
    height, width = image.shape[:2]
    top = np.clip(np.rint(centroids[:, 1]).astype(np.int64) - BOX // 2, 0, height - BOX)
    left = np.clip(np.rint(centroids[:, 0]).astype(np.int64) - BOX // 2, 0, width - BOX)
    offsets = (np.arange(BOX)[:, None] * width + np.arange(BOX)[None, :]).ravel()
    boxes = (top * width + left)[:, None] + offsets[None, :]
    magnitude = np.stack([np.take(plane, boxes) for plane in cv2.split(magnitude)])
    orientation = np.stack([np.take(plane, boxes) for plane in cv2.split(orientation)])
    magnitude_bin = np.minimum((magnitude * (N_BINS / MAGNITUDE_MAX)).astype(np.int32), N_BINS - 1)
    orientation_bin = (orientation * (N_BINS / np.pi) + 0.5).astype(np.int32)
    orientation_bin[orientation_bin == N_BINS] = 0

    def histograms(bin_index, weights):
        n_channels, m, _ = bin_index.shape
        offsets = (np.arange(m, dtype=np.int32)[None, :, None] * n_channels
                   + np.arange(n_channels, dtype=np.int32)[:, None, None]) * N_BINS
        hist = np.bincount((bin_index + offsets).ravel(), weights=None if weights is None else weights.ravel(),
                           minlength=m * n_channels * N_BINS)
        return hist.reshape(m, n_channels, N_BINS)

    mag_hist = histograms(magnitude_bin, None) / boxes.shape[1]
    ori_hist = histograms(orientation_bin, magnitude)
    total = ori_hist.sum(axis=2, keepdims=True)
    ori_hist = np.divide(ori_hist, total, out=np.zeros_like(ori_hist), where=total > 1e-9)
    m = len(centroids)
    return mag_hist.reshape(m, -1), ori_hist.reshape(m, -1)


def bincount_colour(image, superpixels, m, size):
    """colour_features as it was: one np.bincount per statistic."""
    flat = superpixels.ravel()
    rgb = image.reshape(-1, 3)
    denom = np.maximum(size, 1)[:, None]
    sums = np.stack([np.bincount(flat, weights=rgb[:, c], minlength=m)[:m] for c in range(3)], axis=1)
    squares = np.stack([np.bincount(flat, weights=SQUARES[rgb[:, c]], minlength=m)[:m] for c in range(3)], axis=1)
    mean = sums / (255.0 * denom)
    std = np.sqrt(np.maximum(squares / (255.0 ** 2 * denom) - mean ** 2, 0.0))
    hsv = cv2.cvtColor(image, cv2.COLOR_RGB2HSV).reshape(-1, 3)
    codes = np.column_stack([HSV_CODES[c][hsv[:, c]] for c in range(3)])
    index = flat.astype(np.int32)[:, None] * (3 * N_BINS) + codes
    hist = np.bincount(index.ravel(), minlength=m * 3 * N_BINS)[:m * 3 * N_BINS].reshape(m, 3 * N_BINS) / denom
    return mean, std, hist


def bincount_cone(image, superpixels, m, size):
    """hsv_cone_means as it was: float weights added by np.bincount in raster order."""
    hsv = cv2.cvtColor(image, cv2.COLOR_RGB2HSV).reshape(-1, 3)
    saturation = hsv[:, 1] / 255.0
    cone = (saturation * HUE_COS[hsv[:, 0]], saturation * HUE_SIN[hsv[:, 0]], hsv[:, 2] / 255.0)
    flat = superpixels.ravel()
    denom = np.maximum(size, 1)
    return np.stack([np.bincount(flat, weights=c, minlength=m)[:m] / denom for c in cone], axis=1)


def images():
    rng = np.random.default_rng(7)
    coarse = rng.integers(0, 256, (20, 60, 3), dtype=np.uint8)
    blobs = cv2.resize(coarse, (700, 230), interpolation=cv2.INTER_CUBIC)
    noisy = np.clip(blobs.astype(np.int16) + rng.integers(-30, 31, blobs.shape, dtype=np.int16), 0, 255).astype(np.uint8)
    from cqp_env.sources.synthetic import SyntheticDrive

    simulated = SyntheticDrive("urban-traffic", seed=5, horizontal_resolution_deg=2.0).frame(2).image
    return [noisy, rng.integers(0, 256, (64, 96, 3), dtype=np.uint8), simulated]


@pytest.fixture(scope="module", params=range(3), ids=["blobs", "noise", "simulated"])
def segmented(request):
    image = images()[request.param]
    superpixels, m = slic_superpixels(image, n_segments=400)
    return image, superpixels, m, superpixel_centroids(superpixels, m), superpixel_sizes(superpixels, m)


def bincount_centroids(superpixels, m):
    """superpixel_centroids as it was: coordinates weighted by np.bincount."""
    rows, cols = np.indices(superpixels.shape)
    flat = superpixels.ravel()
    size = np.maximum(superpixel_sizes(superpixels, m), 1)
    x = np.bincount(flat, weights=cols.ravel(), minlength=m)[:m] / size
    y = np.bincount(flat, weights=rows.ravel(), minlength=m)[:m] / size
    return np.stack([x, y], axis=1)


def bincount_majority(values, superpixels, m, n_values, ignore=None):
    """superpixel_majority as it was: the (superpixel, value) codes counted by np.bincount."""
    values, flat = np.asarray(values).ravel(), superpixels.ravel()
    counted = np.ones(len(values), bool) if ignore is None else values != ignore
    codes = flat[counted].astype(np.int64) * n_values + values[counted].astype(np.int64)
    counts = np.bincount(codes, minlength=m * n_values)[:m * n_values].reshape(m, n_values)
    majority = counts.argmax(1)
    top = counts[np.arange(m), majority]
    majority[top == 0] = -1
    return majority, top / np.maximum(superpixel_sizes(superpixels, m), 1)


def assert_same_bits(actual, expected):
    for a, b in zip(actual, expected):
        assert a.dtype == b.dtype and a.shape == b.shape
        assert a.tobytes() == b.tobytes()


def test_centroids_are_the_bincount_ones(segmented):
    _, superpixels, m, centroids, _ = segmented
    assert_same_bits([centroids], [bincount_centroids(superpixels, m)])
    with pytest.raises(ValueError, match="0..m-1"):
        superpixel_centroids(superpixels, m - 1)


def test_majorities_are_the_bincount_ones(segmented):
    _, superpixels, m, _, _ = segmented
    rng = np.random.default_rng(2)
    labels = rng.integers(0, 7, superpixels.shape).astype(np.uint8)
    labels[rng.random(superpixels.shape) < 0.3] = 255
    labels[superpixels == 0] = 255  # a superpixel with no counted pixel
    for values, n_values, ignore in ((labels, 7, 255), (labels.astype(np.int64) % 3, 3, None)):
        assert_same_bits(superpixel_majority(values, superpixels, m, n_values, ignore),
                         bincount_majority(values, superpixels, m, n_values, ignore))
    with pytest.raises(ValueError, match=r"0\.\.6 \(or be 255\), found \[9\]"):
        superpixel_majority(np.where(labels == 3, 9, labels), superpixels, m, 7, ignore=255)


def test_texture_histograms_are_the_bincount_ones(segmented):
    image, _, _, centroids, _ = segmented
    assert_same_bits(texture_features(image, centroids), bincount_texture(image, centroids))


def test_colour_statistics_are_the_bincount_ones(segmented):
    image, superpixels, m, _, size = segmented
    assert_same_bits(colour_features(image, superpixels, m, size), bincount_colour(image, superpixels, m, size))


def test_cone_means_are_the_bincount_ones(segmented):
    image, superpixels, m, _, size = segmented
    assert_same_bits([hsv_cone_means(image, superpixels, m, size)], [bincount_cone(image, superpixels, m, size)])


def test_all_pixels_is_the_masked_store(segmented):
    """all_pixels as sky_view took it: True stored, then False at the superpixel of every pixel outside the mask
    (a superpixel without pixels stays True)."""
    from cqp_env.perception.pixel_sums import all_pixels

    _, superpixels, m, _, _ = segmented
    rng = np.random.default_rng(6)
    for mask in (rng.random(superpixels.shape) < 0.999, superpixels % 5 != 0, np.ones(superpixels.shape, bool),
                 np.zeros(superpixels.shape, bool)):
        expected = np.ones(m + 1, bool)
        expected[superpixels[~mask]] = False
        np.testing.assert_array_equal(all_pixels(superpixels, mask, m + 1), expected)
