"""What the shaders need of each closest hit, in one compiled pass over the rays (numba): the triangle's attributes,
its uv at the hit and its normal turned to face the ray, the same float32 operations in the same order as the
numpy gather, barycentric interpolation and einsum they replace (tests/test_synthetic_kernels.py holds them to it).
"""
from __future__ import annotations

import numba
import numpy as np


@numba.njit(cache=True, nogil=True)
def hit_attributes(t, primitive, normal, bary, directions, attributes, no_hit):
    """(normal N×3, material N, uv N×2, colour N×3, param N×2) of N hits: t (inf where a ray hits nothing),
    primitive ids, open3d's normals and barycentric uvs, the rays' directions, and the attribute rows of the
    scene's triangles (colour 3, texture parameters 2, material 1, corner uvs 6) with a last row for a miss."""
    n = len(t)
    last = len(attributes) - 1
    facing = np.empty((n, 3), np.float32)
    material = np.empty(n, np.uint8)
    uv = np.empty((n, 2), np.float32)
    colour = np.empty((n, 3), np.float32)
    param = np.empty((n, 2), np.float32)
    for i in range(n):
        hit = np.isfinite(t[i])
        row = attributes[primitive[i] if hit else last]
        colour[i, 0], colour[i, 1], colour[i, 2] = row[0], row[1], row[2]
        param[i, 0], param[i, 1] = row[3], row[4]
        material[i] = np.uint8(row[5]) if hit else no_hit
        b0, b1 = bary[i, 0], bary[i, 1]
        for k in range(2):
            corner = row[6 + k]
            uv[i, k] = corner + b0 * (row[8 + k] - corner) + b1 * (row[10 + k] - corner)
        n0, n1, n2 = normal[i, 0], normal[i, 1], normal[i, 2]
        if n0 * directions[i, 0] + n1 * directions[i, 1] + n2 * directions[i, 2] > 0:
            n0, n1, n2 = -n0, -n1, -n2
        facing[i, 0], facing[i, 1], facing[i, 2] = n0, n1, n2
    return facing, material, uv, colour, param
