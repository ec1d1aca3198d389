"""Per-superpixel sums over pixels in one compiled pass each (numba): what np.bincount gave, bit for bit.

np.bincount makes one pass over the pixels per statistic, each after building an index and a weight array;
these loops read every pixel once. Sums of integers are exact in any order; sums of floats are taken in
the order np.bincount takes them (raster order of the pixels, or of a box), so they are the same bits.
tests/test_perception_pixel_sums.py holds each to its np.bincount form.
"""
from __future__ import annotations

import numba
import numpy as np


@numba.njit(cache=True, nogil=True)
def position_sums(superpixels, m):
    """(pixel count, Σ column, Σ row) of each superpixel, as float64 (m each)."""
    height, width = superpixels.shape
    count = np.zeros(m, np.int64)
    cols = np.zeros(m, np.int64)
    rows = np.zeros(m, np.int64)
    for y in range(height):
        for x in range(width):
            k = superpixels[y, x]
            if k < 0 or k >= m:
                raise ValueError("superpixel ids must lie in 0..m-1")
            count[k] += 1
            cols[k] += x
            rows[k] += y
    return count.astype(np.float64), cols.astype(np.float64), rows.astype(np.float64)


@numba.njit(cache=True, nogil=True)
def value_counts(superpixels, values, m, n_values, ignore):
    """Pixels of each value 0..n_values−1 in each superpixel (m×n_values int64), pixels equal to `ignore` not
    counted; (superpixel ids outside 0..m−1 or values outside the range and not `ignore`: ValueError)."""
    height, width = superpixels.shape
    counts = np.zeros((m, n_values), np.int64)
    for y in range(height):
        for x in range(width):
            k, value = superpixels[y, x], values[y, x]
            if value == ignore:
                continue
            if k < 0 or k >= m:
                raise ValueError("superpixel ids must lie in 0..m-1")
            if value < 0 or value >= n_values:
                raise ValueError("values must lie in 0..n_values-1")
            counts[k, value] += 1
    return counts


@numba.njit(cache=True, nogil=True)
def colour_sums(superpixels, rgb, hsv, hsv_codes, m):
    """(Σ RGB values m×3, Σ their squares m×3, HSV histogram counts m×B) of each superpixel, as float64;
    `hsv_codes[c, v]` is the bin of value v of HSV channel c in the flat histogram of B bins."""
    height, width = superpixels.shape
    sums = np.zeros((m, 3), np.int64)
    squares = np.zeros((m, 3), np.int64)
    counts = np.zeros((m, hsv_codes.max() + 1), np.int64)
    for y in range(height):
        for x in range(width):
            k = superpixels[y, x]
            if k < 0 or k >= m:
                raise ValueError("superpixel ids must lie in 0..m-1")
            for c in range(3):
                value = np.int64(rgb[y, x, c])
                sums[k, c] += value
                squares[k, c] += value * value
                counts[k, hsv_codes[c, hsv[y, x, c]]] += 1
    return sums.astype(np.float64), squares.astype(np.float64), counts.astype(np.float64)


@numba.njit(cache=True, nogil=True)
def cone_sums(superpixels, hsv, hue_cos, hue_sin, m):
    """Σ over each superpixel's pixels, in raster order, of (s·cos h, s·sin h, v) with s, v = 8-bit / 255
    (m×3 float64)."""
    height, width = superpixels.shape
    sums = np.zeros((m, 3), np.float64)
    for y in range(height):
        for x in range(width):
            k = superpixels[y, x]
            if k < 0 or k >= m:
                raise ValueError("superpixel ids must lie in 0..m-1")
            saturation = np.float64(hsv[y, x, 1]) / 255.0
            sums[k, 0] += saturation * hue_cos[hsv[y, x, 0]]
            sums[k, 1] += saturation * hue_sin[hsv[y, x, 0]]
            sums[k, 2] += np.float64(hsv[y, x, 2]) / 255.0
    return sums


@numba.njit(cache=True, nogil=True)
def box_histograms(magnitude, angle, top, left, box, n_bins, magnitude_scale, orientation_scale):
    """Per box (top, left: m corners of box×box windows) and channel of the H×W×C float32 gradient maps:
    counts of the magnitude bins and magnitude-weighted sums (float64, in the box's raster order) of the
    orientation bins, m×C×n_bins each. Bins as the features define them, in float32: ⌊magnitude·scale⌋
    capped at the last bin; the angle in [0, 2π] taken mod π by one exact subtraction, then
    ⌊orientation·scale + ½⌋ with n_bins wrapped to 0."""
    m, channels = len(top), magnitude.shape[2]
    counts = np.zeros((m, channels, n_bins), np.float64)
    weights = np.zeros((m, channels, n_bins), np.float64)
    half, half_turn = np.float32(0.5), np.float32(np.pi)
    for i in range(m):
        for y in range(top[i], top[i] + box):
            for x in range(left[i], left[i] + box):
                for c in range(channels):
                    value = magnitude[y, x, c]
                    counts[i, c, min(int(value * magnitude_scale), n_bins - 1)] += 1.0
                    turn = angle[y, x, c]
                    orientation = turn - half_turn if turn >= half_turn else turn
                    bin_ = int(orientation * orientation_scale + half)
                    weights[i, c, 0 if bin_ == n_bins else bin_] += np.float64(value)
    return counts, weights


@numba.njit(cache=True, nogil=True)
def all_pixels(superpixels, mask, m):
    """m bool: `mask` (H×W bool) holds at every pixel of the superpixel (True for one without pixels)."""
    height, width = superpixels.shape
    every = np.ones(m, np.bool_)
    for y in range(height):
        for x in range(width):
            if not mask[y, x]:
                every[superpixels[y, x]] = False
    return every
