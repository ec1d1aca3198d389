"""The sky's reflection on glossy surface hits in two compiled passes (numba) around numpy's power: the float32
operations of the numpy form in `shading.radiance` it replaces, in their order (tests/test_synthetic_kernels.py)."""
from __future__ import annotations

import numba
import numpy as np


def sky_reflection(colour, normal, view, gloss, env_up, env_down):
    """Blend the sky into `colour` (N×3, in place) where gloss > 0, weighted by gloss and Schlick's Fresnel term:
    `env_up` where the reflected ray rises, `env_down` where it falls."""
    index, cosine, grazing = _view_cosines(normal, view, gloss)
    if len(index):
        _blend(colour, normal, view, gloss, index, cosine, grazing ** 5, env_up, env_down)
    return colour


@numba.njit(cache=True, nogil=True)
def _view_cosines(normal, view, gloss):
    """(index, n·d, 1 − clip(−n·d, 0, 1)) of the hits with gloss > 0; n·d summed as numpy's sum over 3 does."""
    index = np.flatnonzero(gloss > 0)
    cosine = np.empty(len(index), np.float32)
    grazing = np.empty(len(index), np.float32)
    zero, one = np.float32(0), np.float32(1)
    for k in range(len(index)):
        i = index[k]
        s = zero + normal[i, 0] * view[i, 0]
        s = s + normal[i, 1] * view[i, 1]
        s = s + normal[i, 2] * view[i, 2]
        c = -s
        c = zero if c < zero else c   # np.clip: NaN passes (a signed zero does not matter: 1 − ±0 = 1)
        c = one if c > one else c
        cosine[k], grazing[k] = s, one - c
    return index, cosine, grazing


@numba.njit(cache=True, nogil=True)
def _blend(colour, normal, view, gloss, index, cosine, grazing5, env_up, env_down):
    """colour·(1 − weight/2) + weight·env at the glossy hits, weight = gloss·(0.1 + 0.9·(0.04 + 0.96·grazing⁵))."""
    two, half, one = np.float32(2), np.float32(0.5), np.float32(1)
    for k in range(len(index)):
        i = index[k]
        fresnel = np.float32(0.04) + np.float32(0.96) * grazing5[k]
        weight = gloss[i] * (np.float32(0.1) + np.float32(0.9) * fresnel)
        env = env_up if view[i, 2] - two * cosine[k] * normal[i, 2] > 0 else env_down
        keep = one - half * weight
        for c in range(3):
            colour[i, c] = colour[i, c] * keep + weight * env[c]
