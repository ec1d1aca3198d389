"""Local shape of 3×3 covariances in closed form (numba), for laser_geometry.eigen_shape.

LAPACK's eigh took a tenth of a scan frame's perception, one call per laser point. Here the eigenvalues
come from the trigonometric solution of the characteristic cubic (Smith, CACM 4(4), 1961) and the normal
(the eigenvector of the smallest eigenvalue) from the longest cross product of two rows of A − λ3·I. Both
lose accuracy where two eigenvalues (nearly) coincide, so such a matrix is marked unsettled and left to
LAPACK (about 1 % of a scan's points): elsewhere the shape agrees with LAPACK's to 1e-13 (16 real and simulated
scans: ≤ 1e-14 on linearity, planarity and scatter, ≤ 1.4e-13 on verticality; tests/test_perception_closed_form_shape.py).
"""
from __future__ import annotations

import math

import numba
import numpy as np

# a matrix is left to LAPACK when 1 − |r| (r = cos 3φ of the cubic's solution) or the gap λ2 − λ3 relative
# to λ1 is below these: there the closed form's rounding is amplified past 1e-13
MIN_ANGLE_MARGIN = 1e-4
MIN_RELATIVE_GAP = 1e-2


@numba.njit(cache=True, nogil=True)
def closed_form_shape(covariance):
    """(N×4 linearity, planarity, scatter, verticality of N symmetric 3×3 covariances, N bool: settled here).

    Rows not settled (two eigenvalues nearly equal, or λ1 ≤ 0) hold NaN and are for LAPACK."""
    n = len(covariance)
    shape = np.full((n, 4), np.nan)
    settled = np.zeros(n, np.bool_)
    m = np.empty((3, 3))
    for p in range(n):
        a = covariance[p]
        a00, a11, a22, a01, a02, a12 = a[0, 0], a[1, 1], a[2, 2], a[0, 1], a[0, 2], a[1, 2]
        q = (a00 + a11 + a22) / 3.0
        off = a01 * a01 + a02 * a02 + a12 * a12
        spread = math.sqrt(((a00 - q) ** 2 + (a11 - q) ** 2 + (a22 - q) ** 2 + 2.0 * off) / 6.0)
        if not spread > 0.0:
            continue
        b00, b11, b22 = (a00 - q) / spread, (a11 - q) / spread, (a22 - q) / spread
        b01, b02, b12 = a01 / spread, a02 / spread, a12 / spread
        r = 0.5 * (b00 * (b11 * b22 - b12 * b12) - b01 * (b01 * b22 - b12 * b02) + b02 * (b01 * b12 - b11 * b02))
        if not 1.0 - abs(r) >= MIN_ANGLE_MARGIN:
            continue
        phi = math.acos(r) / 3.0
        l1 = q + 2.0 * spread * math.cos(phi)
        l3 = q + 2.0 * spread * math.cos(phi + 2.0 * math.pi / 3.0)
        l2 = 3.0 * q - l1 - l3
        if not (l1 > 0.0 and l2 - l3 >= MIN_RELATIVE_GAP * l1):
            continue
        # the normal: A − λ3·I has rank 2, its rows span the plane orthogonal to it
        for i in range(3):
            for j in range(3):
                m[i, j] = a[i, j] - l3 if i == j else a[i, j]
        best, normal_z = -1.0, 0.0
        for i, j in ((0, 1), (0, 2), (1, 2)):
            cx = m[i, 1] * m[j, 2] - m[i, 2] * m[j, 1]
            cy = m[i, 2] * m[j, 0] - m[i, 0] * m[j, 2]
            cz = m[i, 0] * m[j, 1] - m[i, 1] * m[j, 0]
            length = cx * cx + cy * cy + cz * cz
            if length > best:
                best, normal_z = length, abs(cz) / math.sqrt(length) if length > 0.0 else 0.0
        l1, l2, l3 = max(l1, 0.0), max(l2, 0.0), max(l3, 0.0)
        shape[p, 0], shape[p, 1], shape[p, 2], shape[p, 3] = (l1 - l2) / l1, (l2 - l3) / l1, l3 / l1, normal_z
        settled[p] = True
    return shape, settled
