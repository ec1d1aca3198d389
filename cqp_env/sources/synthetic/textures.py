"""Procedural surface appearance: albedo by material from texture coordinates, and the laser reflectance.

Patterns (lane markings, paving joints, facade windows, foliage) are functions of the hit's uv (metres)
and per-triangle parameters, so the camera and the laser see the same markings and windows.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from scipy.ndimage import gaussian_filter

from .albedo import (TILE, bilinear_noise, facade_albedo, grain_albedo, leaves_albedo, paving_albedo,
                     road_albedo)
from .materials import MATERIAL_GLASS, MATERIAL_GLOSS, MATERIAL_ID, MATERIAL_REFLECTANCE

DASH_PERIOD, DASH_LENGTH = 9.0, 3.0      # German urban lane lines: 3 m dash, 6 m gap
LINE_HALF_WIDTH = 0.06
DETAIL = True  # leaf clusters, facade weathering, street repairs (world calibration K3; world_regression undoes them)


@lru_cache(maxsize=1)
def _noise_tile():
    """A periodic 256×256 smooth value-noise tile in [0, 1] (fixed, the same for every drive)."""
    rng = np.random.default_rng(20170101)
    tile = gaussian_filter(rng.random((TILE, TILE)), sigma=1.2, mode="wrap")
    tile = (tile - tile.min()) / (tile.max() - tile.min())
    return tile.astype(np.float32)


def noise(u, v, cell: float):
    """Bilinear value noise at (u, v) metres with the given cell size (period TILE·cell), float32."""
    return bilinear_noise(_noise_tile(), u, v, u.dtype.type(cell), v.dtype.type(cell))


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


STREET_MATERIALS = ("road", "kerb", "sidewalk", "plaza")
WET_DARKENING, WET_GLOSS, WET_ECHO = 0.6, 0.5, 0.5  # of street surfaces under a water film (wetness 1)


def wet_street(albedo, reflectance, gloss, idx, wetness):
    """A water film on the street hits `idx` (wetness in (0, 1]), in place: darker (albedo may be None), glossy
    and echoing less laser light back."""
    reflectance[idx] *= 1 - WET_ECHO * wetness
    gloss[idx] = np.maximum(gloss[idx], WET_GLOSS * wetness)
    if albedo is not None:
        albedo[idx] *= 1 - WET_DARKENING * wetness


def surface(material, uv, colour, param, with_albedo=True, wetness=0.0) -> Surface:
    """Evaluate the materials' textures at N hits (material N uint8, uv N×2, colour N×3, param N×2); a wet
    street (wetness in [0, 1]) is darker, glossy (it mirrors the sky) and echoes less laser light back."""
    # np.take rather than fancy indexing gathers the same elements far faster
    reflectance = np.take(MATERIAL_REFLECTANCE, material)
    glass = np.take(MATERIAL_GLASS, material)
    gloss = np.take(MATERIAL_GLOSS, material)
    albedo = colour.astype(np.float32, copy=True) if with_albedo else None
    order = np.argsort(material, kind="stable")  # radix sort of uint8: hits grouped by material
    bounds = np.searchsorted(material[order], np.arange(len(MATERIAL_ID) + 1))

    def where(name):
        m = MATERIAL_ID[name]
        return order[bounds[m]:bounds[m + 1]]

    tile = _noise_tile()
    idx = where("road")
    if len(idx):
        road_uv, road_param = np.take(uv, idx, axis=0), np.take(param, idx, axis=0)
        paint = lane_marking(road_uv, road_param)
        reflectance[idx[paint]] = 0.75
        if with_albedo:
            rv = road_uv[:, 1]
            width = np.maximum(road_param[:, 0], 1.0)
            track = 1.0 - 0.08 * np.exp(-((np.mod(rv, width) - 0.25 * width) ** 2) / 0.1)  # worn wheel tracks
            road_albedo(albedo, colour, uv, idx, track, paint, tile, DETAIL)
    for name, size in (("sidewalk", 0.35), ("plaza", 0.6)):
        idx = where(name)
        if len(idx) and with_albedo:
            paving_albedo(albedo, uv, idx, np.float32(size), tile, DETAIL)
    for name, cell, contrast, clusters in (("grass", 0.11, 0.9, 0.5), ("foliage", 0.09, 1.2, 0.32),
                                           ("hedge", 0.07, 1.0, 0.25)):
        idx = where(name)
        if len(idx) and with_albedo:
            leaves_albedo(albedo, uv, idx, cell, contrast, clusters, tile, DETAIL)
    idx = where("facade")
    if len(idx):
        facade_uv, facade_param = np.take(uv, idx, axis=0), np.take(param, idx, axis=0)
        window, frame = facade_windows(facade_uv, facade_param)
        reflectance[idx[window]] = 0.05
        glass[idx[window]] = True
        gloss[idx[window]] = 0.45
        if with_albedo:
            cornice = np.mod(facade_uv[:, 1], np.maximum(facade_param[:, 0], 1.0)) < 0.12
            facade_albedo(albedo, colour, uv, param, idx, cornice, window, frame, tile, DETAIL)
    for name, cu_, cv_, amount in (("trunk", 0.02, 0.4, 0.5), ("roof", 0.3, 0.05, 0.3), ("kerb", 0.11, 0.11, 0.3),
                                   ("cloth", 0.05, 0.05, 0.2), ("metal", 0.1, 0.1, 0.2), ("clutter", 0.1, 0.1, 0.3)):
        idx = where(name)
        if len(idx) and with_albedo:
            grain_albedo(albedo, uv, idx, np.float32(cu_), np.float32(cv_), amount, tile)
    idx = where("paint")
    if len(idx):  # light paints return more laser light than dark ones
        reflectance[idx] *= 0.6 + 0.8 * np.take(colour, idx, axis=0).mean(axis=1)
    if wetness > 0:
        wet_street(albedo, reflectance, gloss, np.concatenate([where(name) for name in STREET_MATERIALS]), wetness)
    return Surface(albedo, reflectance, glass, gloss)
