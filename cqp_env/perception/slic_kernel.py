"""OpenCV's SLIC (ximgproc, algorithm SLIC) re-written with numba: the same labels bit for bit, about three
times faster.

OpenCV runs one parallel_for_ per seed and iteration (8000 tiny loops on a KITTI frame, each reading
pixels through a per-pixel type switch), so its cost is mostly overhead. This module does the same
arithmetic in the same order: float32 distances summed channel by channel, seeds visited in order with
the strict `<`, centres as float32 sums divided by float32 counts, and the same seed grid, seed
perturbation and connectivity pass (opencv_contrib modules/ximgproc/src/slic.cpp). The centre sums are
of integers below 2^24, so they are exact in float32 whatever the order. tests/test_perception_slic.py
holds the labels to cv2's.
"""
from __future__ import annotations

import numba
import numpy as np

F32 = np.float32
INT_MAX = np.iinfo(np.int32).max
DX8 = np.array([-1, -1, 0, 1, 1, 1, 0, -1], np.int64)
DY8 = np.array([0, -1, -1, -1, 0, 1, 1, 1], np.int64)


def slic_labels(lab: np.ndarray, region_size: int, ruler: float, iterations: int, min_element_size: int) -> np.ndarray:
    """What `cv2.ximgproc.createSuperpixelSLIC(lab, SLIC, region_size, ruler)` then `iterate(iterations)`,
    `enforceLabelConnectivity(min_element_size)` and `getLabels()` give (H×W int32), for an 8-bit
    3-channel image."""
    lab = np.ascontiguousarray(lab)
    if lab.ndim != 3 or lab.shape[2] != 3 or lab.dtype != np.uint8:
        raise ValueError(f"slic_labels: lab must be an H×W×3 uint8 array, got {lab.shape} {lab.dtype}")
    if not 0 <= min_element_size <= 100:
        raise ValueError(f"slic_labels: min_element_size must lie in 0..100, got {min_element_size!r}")
    seeds, seeds_x, seeds_y = _initial_seeds(lab, int(region_size))
    ratio = F32(int(region_size)) / F32(ruler)
    xywt = ratio * ratio  # (m_region_size / m_ruler)², in float32 as OpenCV
    labels = np.zeros(lab.shape[:2], np.int32)
    _iterate(lab, seeds, seeds_x, seeds_y, labels, int(region_size), xywt, int(iterations))
    if min_element_size == 0:
        return labels
    return _enforce_connectivity(labels, len(seeds_x), int(min_element_size))


def _initial_seeds(lab, step):
    """GetChSeedsS and PerturbSeeds: seeds on the grid, each moved to the lowest-gradient pixel of its 3×3
    neighbourhood (as OpenCV does: only when both of its coordinates change)."""
    height, width, channels = lab.shape
    x_strips = int(F32(0.5) + F32(width) / F32(step))
    y_strips = int(F32(0.5) + F32(height) / F32(step))
    x_error = int(F32(width - step * x_strips) / F32(x_strips))  # (int) truncates towards zero, as int() does
    y_error = int(F32(height - step * y_strips) / F32(y_strips))
    cols = np.arange(x_strips) * (step + x_error) + step // 2
    rows = np.arange(y_strips) * (step + y_error) + step // 2
    cols, rows = cols[cols <= width - 1], rows[rows <= height - 1]
    n_seeds = x_strips * y_strips  # seeds off the image stay at (0, 0) with zero colour, as in OpenCV
    seeds = np.zeros((n_seeds, channels), F32)
    seeds_x, seeds_y = np.zeros(n_seeds, F32), np.zeros(n_seeds, F32)
    n = len(rows) * len(cols)
    seeds_y[:n], seeds_x[:n] = np.repeat(rows, len(cols)), np.tile(cols, len(rows))
    seeds[:n] = lab[seeds_y[:n].astype(np.int64), seeds_x[:n].astype(np.int64)]
    _perturb(lab, seeds, seeds_x, seeds_y)
    return seeds, seeds_x, seeds_y


@numba.njit(cache=True)
def _edge(lab, y, x):
    """DetectChEdges at one pixel: Σ over channels of the squared central differences in x and y (Sobel,
    ksize 1, border reflected without its edge pixel); integers, so exactly OpenCV's float32 sums."""
    height, width = lab.shape[0], lab.shape[1]
    left, right = (x - 1 if x > 0 else 1), (x + 1 if x < width - 1 else width - 2)
    up, down = (y - 1 if y > 0 else 1), (y + 1 if y < height - 1 else height - 2)
    total = 0
    for b in range(lab.shape[2]):
        dx = np.int64(lab[y, right, b]) - np.int64(lab[y, left, b])
        dy = np.int64(lab[down, x, b]) - np.int64(lab[up, x, b])
        total += dx * dx + dy * dy
    return total


@numba.njit(cache=True)
def _perturb(lab, seeds, seeds_x, seeds_y):
    height, width = lab.shape[0], lab.shape[1]
    for n in range(len(seeds_x)):
        ox, oy = int(seeds_x[n]), int(seeds_y[n])
        store_x, store_y = ox, oy
        lowest = _edge(lab, oy, ox)
        for i in range(8):
            nx, ny = ox + DX8[i], oy + DY8[i]
            if 0 <= nx < width and 0 <= ny < height:
                edge = _edge(lab, ny, nx)
                if edge < lowest:
                    store_x, store_y, lowest = nx, ny, edge
        if store_x != ox and store_y != oy:
            seeds_x[n], seeds_y[n] = F32(store_x), F32(store_y)
            for b in range(lab.shape[2]):
                seeds[n, b] = F32(lab[store_y, store_x, b])


def _iterate(lab, seeds, seeds_x, seeds_y, labels, step, xywt, iterations):
    """PerformSLIC: `iterations` rounds of assigning pixels to the nearest seed within ±step, then moving
    every seed to the mean of its pixels."""
    planes = np.ascontiguousarray(lab.transpose(2, 0, 1), dtype=F32)  # each channel a float32 plane
    distance = np.empty(labels.shape, F32)
    for _ in range(iterations):
        distance.fill(np.finfo(F32).max)
        _assign(planes, seeds, seeds_x, seeds_y, labels, distance, step, xywt)
        _move_seeds(planes, labels, seeds, seeds_x, seeds_y)


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _assign(planes, seeds, seeds_x, seeds_y, labels, distance, step, xywt):
    """SLICGrowInvoker for every seed in order: pixels within ±step of a seed take it when it is strictly
    nearer than the nearest so far (colour distance² + spatial distance² / xywt, float32).

    Each row of a seed's window is a loop over unsigned offsets into row slices, its store a select, and
    the division by xywt > 0 needs no zero check (error_model="numpy"), so LLVM vectorises it across
    pixels; every pixel's arithmetic is the same, so are its bits."""
    height, width = labels.shape
    for n in range(len(seeds_x)):
        sx, sy = seeds_x[n], seeds_y[n]
        s0, s1, s2 = seeds[n, 0], seeds[n, 1], seeds[n, 2]
        y1, y2 = max(0, int(sy) - step), min(height, int(sy) + step)
        x1, x2 = max(0, int(sx) - step), min(width, int(sx) + step)
        for y in range(y1, y2):
            dy = F32(y) - sy
            dy2 = dy * dy
            p0, p1, p2 = planes[0, y, x1:x2], planes[1, y, x1:x2], planes[2, y, x1:x2]
            nearest, label = distance[y, x1:x2], labels[y, x1:x2]
            for i in range(np.uint64(max(0, x2 - x1))):
                d0, d1, d2 = p0[i] - s0, p1[i] - s1, p2[i] - s2
                dist = d0 * d0
                dist += d1 * d1
                dist += d2 * d2
                dx = F32(x1 + np.int64(i)) - sx
                dist += (dx * dx + dy2) / xywt
                nearer = dist < nearest[i]
                nearest[i] = dist if nearer else nearest[i]
                label[i] = n if nearer else label[i]


@numba.njit(cache=True, nogil=True)
def _move_seeds(planes, labels, seeds, seeds_x, seeds_y):
    """SeedsCenters and SeedNormInvoker: each seed to the float32 mean colour and position of its pixels
    (a seed without pixels to colour 0 at (0, 0)). The sums are of integers; while every count times the
    largest summand stays below 2^24 they are exact in any order, so they are taken run by run (a row's
    pixels of one label summed, then added to its seed; x and y as integer series), else again pixel by
    pixel in OpenCV's order (columns outer)."""
    height, width = labels.shape
    n_seeds = len(seeds_x)
    sums = np.zeros((n_seeds, 3), np.float32)
    sum_x, sum_y = np.zeros(n_seeds, np.float32), np.zeros(n_seeds, np.float32)
    count = np.zeros(n_seeds, np.int64)
    for y in range(height):
        x = 0
        while x < width:
            k, start = labels[y, x], x
            run0, run1, run2 = F32(0.0), F32(0.0), F32(0.0)
            while x < width and labels[y, x] == k:
                run0 += planes[0, y, x]
                run1 += planes[1, y, x]
                run2 += planes[2, y, x]
                x += 1
            sums[k, 0] += run0
            sums[k, 1] += run1
            sums[k, 2] += run2
            sum_x[k] += F32((start + x - 1) * (x - start) // 2)
            sum_y[k] += F32(y * (x - start))
            count[k] += x - start
    if count.max() * max(width, height, 256) >= 2 ** 24:
        sums[:], sum_x[:], sum_y[:] = 0, 0, 0
        for x in range(width):
            for y in range(height):
                k = labels[y, x]
                for b in range(3):
                    sums[k, b] += planes[b, y, x]
                sum_x[k] += F32(x)
                sum_y[k] += F32(y)
    for k in range(n_seeds):
        size = F32(max(count[k], 1))
        for b in range(3):
            seeds[k, b] = sums[k, b] / size
        seeds_x[k] = sum_x[k] / size
        seeds_y[k] = sum_y[k] / size


@numba.njit(cache=True, nogil=True)
def _enforce_connectivity(labels, n_labels, min_element_size):
    """enforceLabelConnectivity: 4-connected pieces numbered in raster order of their first pixel; a piece
    of at most min_sp_sz pixels takes the number of the last numbered piece beside its first pixel (looked
    at left, up, right, down; else the one taken before)."""
    height, width = labels.shape
    size = height * width
    division = int(F32(100.0) / F32(min_element_size) + F32(0.5))
    smallest = max(3, (size // n_labels) // division)
    flat = labels.ravel()
    out = np.full(size, INT_MAX, np.int32)
    queue = np.empty(size, np.int64)  # flat indices of the piece's pixels, in the order they were reached
    label, adjacent = 0, 0
    for start in range(size):
        if out[start] != INT_MAX:
            continue
        out[start] = label
        queue[0] = start
        column = start % width
        if column > 0 and out[start - 1] != INT_MAX:
            adjacent = out[start - 1]
        if start >= width and out[start - width] != INT_MAX:
            adjacent = out[start - width]
        if column < width - 1 and out[start + 1] != INT_MAX:
            adjacent = out[start + 1]
        if start < size - width and out[start + width] != INT_MAX:
            adjacent = out[start + width]
        own = flat[start]
        count, c = 1, 0
        while c < count:  # breadth first over the 4-neighbours with the same SLIC label
            i = queue[c]
            column = i % width
            for near, inside in ((i - 1, column > 0), (i - width, i >= width), (i + 1, column < width - 1),
                                 (i + width, i < size - width)):
                if inside and out[near] == INT_MAX and flat[near] == own:
                    queue[count] = near
                    out[near] = label
                    count += 1
            c += 1
        if count <= smallest:
            for c in range(count):
                out[queue[c]] = adjacent
            label -= 1
        label += 1
    return out.reshape(height, width)
