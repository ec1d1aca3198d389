"""The Bhattacharyya distance of Eq. 3.4 between histogram rows, one compiled pass over the graph's edges (numba).

numpy gathered both rows of every edge as float64 copies (E×150 each) before its products and sums; here
each pair is read in place. Sums are numpy's pairwise summation (`pairwise_sum`, the order np.add.reduce
takes along a contiguous axis), so the distances are the same bits; tests/test_perception_bhattacharyya.py
holds them to the numpy form.
"""
from __future__ import annotations

import numba
import numpy as np

BLOCK = 128  # numpy's PW_BLOCKSIZE: runs this long are summed with eight accumulators, longer ones halved
MOST = 248  # the longest run whose halves are each at most BLOCK long (one halving; numba caches no recursion)


@numba.njit(cache=True, nogil=True)
def pairwise_sum(values, start, n):
    """Σ values[start:start + n] in float64 as numpy's pairwise summation adds them (n ≤ MOST)."""
    if n <= BLOCK:
        return _block_sum(values, start, n)
    half = n // 2
    half -= half % 8
    if n - half > BLOCK:
        raise ValueError("pairwise_sum: more values than MOST")
    return _block_sum(values, start, half) + _block_sum(values, start + half, n - half)


@numba.njit(cache=True, nogil=True)
def _block_sum(values, start, n):
    """numpy's pairwise_sum of at most BLOCK values: in order below 8, else eight accumulators then the rest."""
    if n < 8:
        total = 0.0
        for k in range(start, start + n):
            total += values[k]
        return total
    r0, r1, r2, r3 = values[start], values[start + 1], values[start + 2], values[start + 3]
    r4, r5, r6, r7 = values[start + 4], values[start + 5], values[start + 6], values[start + 7]
    i = start + 8
    while i < start + n - n % 8:
        r0, r1, r2, r3 = r0 + values[i], r1 + values[i + 1], r2 + values[i + 2], r3 + values[i + 3]
        r4, r5, r6, r7 = r4 + values[i + 4], r5 + values[i + 5], r6 + values[i + 6], r7 + values[i + 7]
        i += 8
    total = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    for k in range(i, start + n):
        total += values[k]
    return total


@numba.njit(cache=True, nogil=True)
def row_bhattacharyya(histograms, first, second):
    """D_B (Eq. 3.4) between rows first[e] and second[e] of histograms (m×B, B ≤ MOST), E float64: 0 for identical rows,
    1 for disjoint ones, 1 where a row is empty; in float64 as numpy's
    √(clip(1 − Σ√(a·b) / √(Σa · Σb), 0, 1))."""
    m, bins = histograms.shape
    row = np.empty(bins)
    totals = np.empty(m)
    for k in range(m):
        for b in range(bins):
            row[b] = np.float64(histograms[k, b])
        totals[k] = pairwise_sum(row, 0, bins)
    out = np.empty(len(first))
    for e in range(len(first)):
        i, j = first[e], second[e]
        for b in range(bins):
            row[b] = np.sqrt(np.float64(histograms[i, b]) * np.float64(histograms[j, b]))
        norm = np.sqrt(totals[i] * totals[j])
        coefficient = pairwise_sum(row, 0, bins) / norm if norm > 0 else 0.0
        out[e] = np.sqrt(min(max(1.0 - coefficient, 0.0), 1.0))
    return out
