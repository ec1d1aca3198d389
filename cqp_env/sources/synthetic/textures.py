"""Procedural surface appearance: albedo by material from texture coordinates, and the laser reflectance.

Patterns (lane markings, paving joints, facade windows, foliage) are functions of the hit's uv (metres)
and per-triangle parameters, so the camera and the laser see the same markings and windows.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numba
import numpy as np
from scipy.ndimage import gaussian_filter

from .materials import MATERIAL_GLASS, MATERIAL_GLOSS, MATERIAL_ID, MATERIAL_REFLECTANCE

TILE = 256
DASH_PERIOD, DASH_LENGTH = 9.0, 3.0      # German urban lane lines: 3 m dash, 6 m gap
LINE_HALF_WIDTH = 0.06


@lru_cache(maxsize=1)
def _noise_tile():
    """A periodic 256×256 smooth value-noise tile in [0, 1] (fixed, the same for every drive)."""
    rng = np.random.default_rng(20170101)
    tile = gaussian_filter(rng.random((TILE, TILE)), sigma=1.2, mode="wrap")
    tile = (tile - tile.min()) / (tile.max() - tile.min())
    return tile.astype(np.float32)


def noise(u, v, cell: float):
    """Bilinear value noise at (u, v) metres with the given cell size (period TILE·cell), float32."""
    return _bilinear_noise(_noise_tile(), u, v, u.dtype.type(cell), v.dtype.type(cell))


@numba.njit(cache=True, nogil=True)
def _bilinear_noise(tile, u, v, cell_u, cell_v):
    """`noise` in one compiled pass: the numpy form's operations in its order, in the inputs' float type until
    the cell fractions, which are float32 as is the rest."""
    out = np.empty(len(u), np.float32)
    one = np.float32(1)
    for n in range(len(u)):
        x, y = u[n] / cell_u, v[n] / cell_v
        fx, fy = np.floor(x), np.floor(y)
        ax, ay = np.float32(x - fx), np.float32(y - fy)
        i0, j0 = np.int64(fx) & (TILE - 1), np.int64(fy) & (TILE - 1)
        i1, j1 = (i0 + 1) & (TILE - 1), (j0 + 1) & (TILE - 1)
        top = tile[j0, i0] * (one - ax) + tile[j0, i1] * ax
        bottom = tile[j1, i0] * (one - ax) + tile[j1, i1] * ax
        out[n] = top * (one - ay) + bottom * ay
    return out


def _hash(i, j):
    """A pseudo-random value in [0, 1) per integer cell (i, j)."""
    h = (i.astype(np.int64) * 73856093) ^ (j.astype(np.int64) * 19349663)
    return ((h * 2654435761) & 0xFFFF).astype(np.float32) / 65536.0


@dataclass
class Surface:
    """Appearance of N hits: albedo N×3 (None when not asked), laser reflectance N, glass N, gloss N."""

    albedo: np.ndarray | None
    reflectance: np.ndarray
    glass: np.ndarray
    gloss: np.ndarray


def lane_marking(uv, param):
    """True where road hits lie on painted lane lines (param = lane width, lanes per direction; 0 = none)."""
    width, lanes = param[:, 0], param[:, 1]
    v = uv[:, 1]
    safe = np.where(width > 0, width, 1.0)
    j = np.round(v / safe)
    near = np.abs(v - j * safe) < LINE_HALF_WIDTH
    dashed = np.mod(uv[:, 0], DASH_PERIOD) < DASH_LENGTH
    return near & (lanes > 0) & (np.abs(j) <= lanes) & ((np.abs(j) == lanes) | dashed)


def facade_windows(uv, param):
    """(window, frame) masks of facade hits (param = floor height, window spacing), ground floor included."""
    floor_h, spacing = np.maximum(param[:, 0], 1.0), np.maximum(param[:, 1], 1.0)
    col = np.mod(uv[:, 0] + 500.0, spacing) / spacing
    row = np.mod(uv[:, 1], floor_h) / floor_h
    inside = (col > 0.25) & (col < 0.75) & (row > 0.3) & (row < 0.82) & (uv[:, 1] > 0.5)
    frame = inside & ((col < 0.28) | (col > 0.72) | (row < 0.34) | (row > 0.78) | (np.abs(col - 0.5) < 0.015))
    return inside & ~frame, frame


def leaf_clusters(u, v, cell):
    """Lit leaf clusters and the shaded gaps between them (cell ≈ a cluster, m): a factor 0.2–1.6 that varies
    at the scale of a superpixel, as a real crown or lawn does."""
    n = noise(u + 41.0, v + 7.0, cell) * 0.6 + noise(u + 3.0, v + 59.0, cell * 0.45) * 0.4
    return 0.2 + 1.4 * np.clip((n - 0.25) * 2.0, 0.0, 1.0)


def weathering(u, v):
    """Stains and streaks of a facade: rain streaks under sills and patches of grime and repairs (factor 0.6–1.3)."""
    streaks = noise(u / 0.35, v / 4.0, 1.0)              # long vertical streaks
    patches = noise(u + 13.0, v + 29.0, 0.9)
    return 0.6 + 0.4 * streaks + 0.3 * np.clip((patches - 0.3) * 2.0, 0.0, 1.0)


def repairs(u, v):
    """Repaired patches and stains of a street surface: darker or lighter asphalt and paving (factor 0.72–1.12)."""
    patch = noise(u + 71.0, v + 23.0, 1.3)
    stain = noise(u + 5.0, v + 97.0, 0.4)
    return np.where(patch > 0.62, 0.78, 1.0) * (0.92 + 0.2 * stain)


STREET_MATERIALS = ("road", "kerb", "sidewalk", "plaza")
WET_DARKENING, WET_GLOSS, WET_ECHO = 0.6, 0.5, 0.5  # of street surfaces under a water film (wetness 1)


def surface(material, uv, colour, param, with_albedo=True, wetness=0.0) -> Surface:
    """Evaluate the materials' textures at N hits (material N uint8, uv N×2, colour N×3, param N×2); a wet
    street (wetness in [0, 1]) is darker, glossy (it mirrors the sky) and echoes less laser light back."""
    reflectance = MATERIAL_REFLECTANCE[material]
    glass = MATERIAL_GLASS[material]
    gloss = MATERIAL_GLOSS[material]
    albedo = colour.astype(np.float32, copy=True) if with_albedo else None
    u, v = uv[:, 0], uv[:, 1]
    order = np.argsort(material, kind="stable")  # radix sort of uint8: hits grouped by material
    bounds = np.searchsorted(material[order], np.arange(len(MATERIAL_ID) + 1))

    def where(name):
        m = MATERIAL_ID[name]
        return order[bounds[m]:bounds[m + 1]]

    idx = where("road")
    if len(idx):
        road_uv, road_param = uv[idx], param[idx]
        paint = lane_marking(road_uv, road_param)
        reflectance[idx[paint]] = 0.75
        if with_albedo:
            ru, rv = road_uv[:, 0], road_uv[:, 1]
            fine = noise(ru, rv, 0.055)
            coarse = noise(ru + 31.0, rv, 1.76)
            width = np.maximum(road_param[:, 0], 1.0)
            track = 1.0 - 0.08 * np.exp(-((np.mod(rv, width) - 0.25 * width) ** 2) / 0.1)  # worn wheel tracks
            local = colour[idx] * ((0.75 + 0.35 * fine) * (0.85 + 0.3 * coarse) * track * repairs(ru, rv))[:, None]
            local[paint] = (0.75 + 0.1 * fine[paint])[:, None] * np.array([0.95, 0.95, 0.92], np.float32)
            albedo[idx] = local
    for name, tile in (("sidewalk", 0.35), ("plaza", 0.6)):
        idx = where(name)
        if len(idx) and with_albedo:
            cu, cv = np.floor(u[idx] / tile), np.floor(v[idx] / tile)
            fu, fv = u[idx] / tile - cu, v[idx] / tile - cv
            joint = (fu < 0.05) | (fv < 0.05)
            shade = ((0.88 + 0.2 * _hash(cu, cv)) * (0.85 + 0.3 * noise(u[idx], v[idx], 0.11)) * np.where(joint, 0.72, 1.0)
                     * repairs(u[idx], v[idx]))
            albedo[idx] *= shade[:, None]
    for name, cell, contrast, clusters in (("grass", 0.11, 0.9, 0.5), ("foliage", 0.09, 1.2, 0.32),
                                           ("hedge", 0.07, 1.0, 0.25)):
        idx = where(name)
        if len(idx) and with_albedo:
            n1 = noise(u[idx], v[idx], cell)
            n2 = noise(u[idx] + 17.0, v[idx] + 5.0, cell * 12)
            shade = (1 - contrast / 2) + contrast * n1
            albedo[idx] *= (shade * leaf_clusters(u[idx], v[idx], clusters))[:, None] * (0.8 + 0.4 * n2[:, None])
            albedo[idx, 0] *= 0.8 + 0.5 * n2       # yellowish and dark-green patches
    idx = where("facade")
    if len(idx):
        facade_uv, facade_param = uv[idx], param[idx]
        window, frame = facade_windows(facade_uv, facade_param)
        reflectance[idx[window]] = 0.05
        glass[idx[window]] = True
        gloss[idx[window]] = 0.45
        if with_albedo:
            fu, fv = facade_uv[:, 0], facade_uv[:, 1]
            fh = np.maximum(facade_param[:, 0], 1.0)
            cornice = np.mod(fv, fh) < 0.12
            local = colour[idx] * ((0.9 + 0.15 * noise(fu, fv, 0.22)) * np.where(cornice, 0.82, 1.0)
                                   * weathering(fu, fv))[:, None]
            spacing = np.maximum(facade_param[window, 1], 1.0)
            lit = _hash(np.floor((fu[window] + 500.0) / spacing), np.floor(fv[window] / fh[window]))
            local[window] = (0.04 + 0.12 * lit ** 2)[:, None] * np.array([0.9, 1.0, 1.1], np.float32)
            local[frame] = 0.7
            albedo[idx] = local
    for name, cu_, cv_, amount in (("trunk", 0.02, 0.4, 0.5), ("roof", 0.3, 0.05, 0.3), ("kerb", 0.11, 0.11, 0.3),
                                   ("cloth", 0.05, 0.05, 0.2), ("metal", 0.1, 0.1, 0.2), ("clutter", 0.1, 0.1, 0.3)):
        idx = where(name)
        if len(idx) and with_albedo:
            shade = (1 - amount / 2) + amount * noise(u[idx] / cu_ * 0.1, v[idx] / cv_ * 0.1, 0.1)
            albedo[idx] *= shade[:, None]
    idx = where("paint")
    if len(idx):  # light paints return more laser light than dark ones
        reflectance[idx] *= 0.6 + 0.8 * colour[idx].mean(axis=1)
    if wetness > 0:
        idx = np.concatenate([where(name) for name in STREET_MATERIALS])
        reflectance[idx] *= 1 - WET_ECHO * wetness
        gloss[idx] = np.maximum(gloss[idx], WET_GLOSS * wetness)
        if with_albedo:
            albedo[idx] *= 1 - WET_DARKENING * wetness
    return Surface(albedo, reflectance, glass, gloss)
