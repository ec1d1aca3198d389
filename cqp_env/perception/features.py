"""Table 3.1 superpixel features (506 values): RGB gradient histograms, RGB mean/std, HSV histograms, location.

Layout (FEATURE_LAYOUT), each histogram block channel-major (R bins, then G, then B; or H, S, V):
- grad_magnitude (150): per channel, 50-bin histogram of the Sobel gradient magnitude over the
  15×15 box centred on the superpixel's centroid (box shifted inside the image at borders),
  normalised locally to sum to 1. Bin width MAGNITUDE_MAX / 50; larger magnitudes fall in the last bin.
- grad_orientation (150): per channel, 50-bin histogram of the unsigned gradient orientation in
  [0, π) over the same box (bin k centred on k·π/50, so the axis directions sit mid-bin), weighted
  by magnitude and divided by the box's total magnitude (all zeros on a flat box).
- rgb_mean, rgb_std (3 + 3): over the superpixel's pixels, in [0, 1] units.
- hsv_hist (150): per channel, 50-bin histogram over the superpixel's pixels (OpenCV 8-bit HSV:
  H in 0..179, S and V in 0..255), each channel's histogram sums to 1.
- location_x, location_y (25 + 25): the normalised centroid t = x / (W−1) (resp. y / (H−1)) spread
  linearly onto the two nearest of 25 evenly spaced bin centres, so Σ_k w_k · k / 24 = t exactly.
"""
from __future__ import annotations

import cv2
import numpy as np

from cqp_env.perception.superpixels import superpixel_centroids, superpixel_sizes
# the compiled pixel sums (numba) are imported inside the functions that use them: numba takes a second to load
# and `cqp-env --help` must not pay for it

N_BINS = 50
N_LOCATION_BINS = 25
BOX = 15
MAGNITUDE_MAX = 128.0  # Sobel magnitude (/8-scaled, i.e. intensity steps per pixel) mapped to the last bin

# 8-bit OpenCV HSV value -> channel·N_BINS + bin (H in 0..179, S and V in 0..255), one row per channel
HSV_CODES = np.stack([(np.arange(256) * N_BINS // extent + channel * N_BINS).astype(np.int32)
                      for channel, extent in enumerate((180, 256, 256))])

FEATURE_LAYOUT = {
    "grad_magnitude": slice(0, 150),
    "grad_orientation": slice(150, 300),
    "rgb_mean": slice(300, 303),
    "rgb_std": slice(303, 306),
    "hsv_hist": slice(306, 456),
    "location_x": slice(456, 481),
    "location_y": slice(481, 506),
}
N_FEATURES = 506


def rgb_gradients(image):
    """Per-channel Sobel gradient magnitude and angle in [0, 2π] (H×W×3 float32 each; the orientation is the
    angle mod π, taken where it is binned)."""
    channels = image.astype(np.float32) / 8.0
    dx = cv2.Sobel(channels, cv2.CV_32F, 1, 0, ksize=3)
    dy = cv2.Sobel(channels, cv2.CV_32F, 0, 1, ksize=3)
    return cv2.cartToPolar(dx, dy)


def box_corners(centroids, shape, box=BOX):
    """(top, left) of the box×box window at each centroid, shifted inside the image (m int64 each)."""
    height, width = shape
    if height < box or width < box:
        raise ValueError(f"image {height}×{width} is smaller than the {box}×{box} gradient box")
    half = box // 2
    top = np.clip(np.rint(centroids[:, 1]).astype(np.int64) - half, 0, height - box)
    left = np.clip(np.rint(centroids[:, 0]).astype(np.int64) - half, 0, width - box)
    return top, left


def texture_features(image, centroids):
    """Gradient-magnitude and orientation histograms over the 15×15 box at each centroid (m×150 each).

    The bins of the boxes' pixels are counted, and their magnitudes added in each box's raster order, in
    one compiled pass (pixel_sums.box_histograms: np.bincount's sums bit for bit)."""
    from cqp_env.perception.pixel_sums import box_histograms

    magnitude, angle = rgb_gradients(image)
    top, left = box_corners(centroids, image.shape[:2])
    counts, ori_hist = box_histograms(magnitude, angle, top, left, BOX, N_BINS,
                                      np.float32(N_BINS / MAGNITUDE_MAX), np.float32(N_BINS / np.pi))
    mag_hist = counts / (BOX * BOX)
    total = ori_hist.sum(axis=2, keepdims=True)
    ori_hist = np.divide(ori_hist, total, out=np.zeros_like(ori_hist), where=total > 1e-9)
    m = len(centroids)
    return mag_hist.reshape(m, -1), ori_hist.reshape(m, -1)


def colour_features(image, superpixels, m, size):
    """RGB mean and std (m×3 each, [0, 1] units) and per-channel HSV histograms (m×150) of each superpixel."""
    from cqp_env.perception.pixel_sums import colour_sums

    denom = np.maximum(size, 1)[:, None]
    hsv = cv2.cvtColor(image, cv2.COLOR_RGB2HSV)
    # sums of the 8-bit values and of their squares are exact; scaled to [0, 1] afterwards
    sums, squares, counts = colour_sums(superpixels, image, hsv, HSV_CODES, m)
    mean = sums / (255.0 * denom)
    std = np.sqrt(np.maximum(squares / (255.0 ** 2 * denom) - mean ** 2, 0.0))
    return mean, std, counts / denom


def location_features(centroids, shape):
    """Centroid x and y, each normalised to [0, 1] and spread linearly over 25 bin centres (m×25 each)."""
    height, width = shape
    out = []
    for coordinate, extent in ((centroids[:, 0], width), (centroids[:, 1], height)):
        t = np.clip(coordinate / max(extent - 1, 1), 0.0, 1.0) * (N_LOCATION_BINS - 1)
        low = np.minimum(np.floor(t).astype(np.int64), N_LOCATION_BINS - 2)
        frac = t - low
        encoded = np.zeros((len(t), N_LOCATION_BINS))
        rows = np.arange(len(t))
        encoded[rows, low] = 1.0 - frac
        encoded[rows, low + 1] += frac
        out.append(encoded)
    return out


def superpixel_features(image, superpixels, m, centroids=None, size=None, texture=None, colour=None):
    """The 506 Table 3.1 features of every superpixel (m×506 float32), laid out as FEATURE_LAYOUT (`texture`,
    `colour`: texture_features and colour_features of the same frame, when they were computed beforehand)."""
    image = np.asarray(image)
    if image.ndim != 3 or image.shape[2] != 3 or image.dtype != np.uint8:
        raise ValueError(f"image must be an H×W×3 uint8 RGB array, got {image.shape} {image.dtype}")
    if superpixels.shape != image.shape[:2]:
        raise ValueError(f"superpixels must have the image's shape {image.shape[:2]}, got {superpixels.shape}")
    centroids = superpixel_centroids(superpixels, m) if centroids is None else centroids
    size = superpixel_sizes(superpixels, m) if size is None else size
    magnitude, orientation = texture_features(image, centroids) if texture is None else texture
    mean, std, hsv = colour_features(image, superpixels, m, size) if colour is None else colour
    loc_x, loc_y = location_features(centroids, image.shape[:2])
    features = np.hstack([magnitude, orientation, mean, std, hsv, loc_x, loc_y]).astype(np.float32)
    return features
