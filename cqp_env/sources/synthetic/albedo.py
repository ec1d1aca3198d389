"""The textured materials' albedo in compiled passes over their hits (numba), value noise included: the float32 and
float64 operations of the numpy forms in `textures.surface` they replace, in their order; np.mod and np.exp stay in
numpy (tests/test_synthetic_kernels.py holds each pass to its numpy form)."""
from __future__ import annotations

import numba
import numpy as np

TILE = 256


@numba.njit(cache=True, nogil=True, inline="always")
def noise_at(tile, u, v, cell_u, cell_v):
    """Bilinear value noise of the periodic `tile` at (u, v) with cell size (cell_u, cell_v), float32: in the
    inputs' float type until the cell fractions."""
    one = np.float32(1)
    x, y = u / cell_u, v / cell_v
    fx, fy = np.floor(x), np.floor(y)
    ax, ay = np.float32(x - fx), np.float32(y - fy)
    i0, j0 = np.int64(fx) & (TILE - 1), np.int64(fy) & (TILE - 1)
    i1, j1 = (i0 + 1) & (TILE - 1), (j0 + 1) & (TILE - 1)
    top = tile[j0, i0] * (one - ax) + tile[j0, i1] * ax
    bottom = tile[j1, i0] * (one - ax) + tile[j1, i1] * ax
    return top * (one - ay) + bottom * ay


@numba.njit(cache=True, nogil=True)
def bilinear_noise(tile, u, v, cell_u, cell_v):
    """`noise_at` of each (u, v)."""
    out = np.empty(len(u), np.float32)
    for n in range(len(u)):
        out[n] = noise_at(tile, u[n], v[n], cell_u, cell_v)
    return out


@numba.njit(cache=True, nogil=True, inline="always")
def _clip01(x):
    """np.clip(x, 0, 1) of a float32 (NaN passes)."""
    x = np.float32(0) if x < np.float32(0) else x
    return np.float32(1) if x > np.float32(1) else x


@numba.njit(cache=True, nogil=True, inline="always")
def _repairs(tile, u, v, detail):
    """Repaired patches and stains of a street surface at one hit (factor 0.72–1.12, 1 without `detail`), float64
    as numpy's where of Python floats made it."""
    f = np.float32
    if not detail:
        return 1.0
    patch = noise_at(tile, u + f(71.0), v + f(23.0), f(1.3), f(1.3))
    stain = noise_at(tile, u + f(5.0), v + f(97.0), f(0.4), f(0.4))
    return (0.78 if patch > f(0.62) else 1.0) * np.float64(f(0.92) + f(0.2) * stain)


@numba.njit(cache=True, nogil=True)
def road_albedo(albedo, colour, uv, idx, track, paint, tile, detail):
    """Asphalt at the road hits `idx` (track: the worn wheel tracks' factor, paint: on a lane line), into albedo."""
    f = np.float32
    for k in range(len(idx)):
        i = idx[k]
        u, v = uv[i, 0], uv[i, 1]
        fine = noise_at(tile, u, v, f(0.055), f(0.055))
        if paint[k]:
            grey = f(0.75) + f(0.1) * fine
            albedo[i, 0], albedo[i, 1], albedo[i, 2] = grey * f(0.95), grey * f(0.95), grey * f(0.92)
            continue
        coarse = noise_at(tile, u + f(31.0), v, f(1.76), f(1.76))
        shade = np.float64((f(0.75) + f(0.35) * fine) * (f(0.85) + f(0.3) * coarse) * track[k]) * _repairs(tile, u, v, detail)
        for c in range(3):
            albedo[i, c] = np.float64(colour[i, c]) * shade


@numba.njit(cache=True, nogil=True, inline="always")
def _at_least_one(x):
    """np.maximum(x, 1.0) of a float32 (NaN passes)."""
    return np.float32(1) if x < np.float32(1) else x


@numba.njit(cache=True, nogil=True, inline="always")
def _hash(i, j):
    """`textures._hash` of one cell: a pseudo-random float32 in [0, 1)."""
    h = (np.int64(i) * 73856093) ^ (np.int64(j) * 19349663)
    return np.float32((h * 2654435761) & 0xFFFF) / np.float32(65536.0)


@numba.njit(cache=True, nogil=True)
def paving_albedo(albedo, uv, idx, tile_size, tile, detail):
    """Paving slabs of side `tile_size` (float32) at the hits `idx`, times their albedo: per-slab shade, joints,
    noise and repairs."""
    f = np.float32
    for k in range(len(idx)):
        i = idx[k]
        u, v = uv[i, 0], uv[i, 1]
        cu, cv = np.floor(u / tile_size), np.floor(v / tile_size)
        joint = (u / tile_size - cu < f(0.05)) or (v / tile_size - cv < f(0.05))
        shade = (np.float64((f(0.88) + f(0.2) * _hash(cu, cv)) * (f(0.85) + f(0.3) * noise_at(tile, u, v, f(0.11), f(0.11))))
                 * (0.72 if joint else 1.0) * _repairs(tile, u, v, detail))
        for c in range(3):
            albedo[i, c] = np.float64(albedo[i, c]) * shade


@numba.njit(cache=True, nogil=True)
def leaves_albedo(albedo, uv, idx, cell, contrast, clusters, tile, detail):
    """Grass, foliage or hedge at the hits `idx`, times their albedo: noise of `cell` (float32) with `contrast`, lit
    leaf clusters of size `clusters` (with `detail`) and yellowish patches; the numpy form's Python floats as float32."""
    f = np.float32
    fine, coarse, base, gain = f(cell), f(cell * 12), f(1 - contrast / 2), f(contrast)
    large, small = f(clusters), f(clusters * 0.45)
    for k in range(len(idx)):
        i = idx[k]
        u, v = uv[i, 0], uv[i, 1]
        n1 = noise_at(tile, u, v, fine, fine)
        n2 = noise_at(tile, u + f(17.0), v + f(5.0), coarse, coarse)
        leaf = f(1)
        if detail:
            n = (noise_at(tile, u + f(41.0), v + f(7.0), large, large) * f(0.6)
                 + noise_at(tile, u + f(3.0), v + f(59.0), small, small) * f(0.4))
            leaf = f(0.2) + f(1.4) * _clip01((n - f(0.25)) * f(2.0))
        shade = ((base + gain * n1) * leaf) * (f(0.8) + f(0.4) * n2)
        for c in range(3):
            albedo[i, c] = albedo[i, c] * shade
        albedo[i, 0] = albedo[i, 0] * (f(0.8) + f(0.5) * n2)


@numba.njit(cache=True, nogil=True)
def facade_albedo(albedo, colour, uv, param, idx, cornice, window, frame, tile, detail):
    """Walls at the facade hits `idx` (weathered, darker under cornices), dark windows lit at random and light
    window frames, into albedo (weathered with `detail`)."""
    f = np.float32
    for k in range(len(idx)):
        i = idx[k]
        u, v = uv[i, 0], uv[i, 1]
        if frame[k]:
            albedo[i, 0], albedo[i, 1], albedo[i, 2] = f(0.7), f(0.7), f(0.7)
        elif window[k]:
            lit = _hash(np.floor((u + f(500.0)) / _at_least_one(param[i, 1])), np.floor(v / _at_least_one(param[i, 0])))
            glow = f(0.04) + f(0.12) * (lit * lit)
            albedo[i, 0], albedo[i, 1], albedo[i, 2] = glow * f(0.9), glow * f(1.0), glow * f(1.1)
        else:
            weathering = f(1)
            if detail:  # rain streaks under sills, grime and repairs
                streaks = noise_at(tile, u / f(0.35), v / f(4.0), f(1.0), f(1.0))
                patches = noise_at(tile, u + f(13.0), v + f(29.0), f(0.9), f(0.9))
                weathering = f(0.6) + f(0.4) * streaks + f(0.3) * _clip01((patches - f(0.3)) * f(2.0))
            shade = (np.float64(f(0.9) + f(0.15) * noise_at(tile, u, v, f(0.22), f(0.22))) * (0.82 if cornice[k] else 1.0)
                     * np.float64(weathering))
            for c in range(3):
                albedo[i, c] = np.float64(colour[i, c]) * shade


@numba.njit(cache=True, nogil=True)
def grain_albedo(albedo, uv, idx, cell_u, cell_v, amount, tile):
    """Stretched noise (cells cell_u × cell_v, float32) of strength `amount` at the hits `idx`, times their albedo."""
    f = np.float32
    base, gain = f(1 - amount / 2), f(amount)
    for k in range(len(idx)):
        i = idx[k]
        shade = base + gain * noise_at(tile, uv[i, 0] / cell_u * f(0.1), uv[i, 1] / cell_v * f(0.1), f(0.1), f(0.1))
        for c in range(3):
            albedo[i, c] = albedo[i, c] * shade
