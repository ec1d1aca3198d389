"""Unary fusion of Eq. 4.1: the pLDA posterior averaged with the FCN's vote for pedestrians and vehicles."""
from __future__ import annotations

import numpy as np

from cqp_env.core.classes import N_CLASSES, PEDESTRIAN, VEHICLE

FCN_CLASSES = (PEDESTRIAN, VEHICLE)


def fuse_unaries(plda, fcn):
    """ψ = φ, except rows the FCN marks as class c ∈ {0, 5}: ψ = 0.5·(φ + e_c) (Eq. 4.1a–e, 4.1d fixed).

    plda: m×7 posteriors φ; fcn: m ints, −1 = no FCN vote. Returns m×7 float64 (rows still sum to 1).
    """
    plda = np.asarray(plda, dtype=np.float64)
    fcn = np.asarray(fcn)
    if plda.ndim != 2 or plda.shape[1] != N_CLASSES:
        raise ValueError(f"plda must be m×{N_CLASSES}, got shape {plda.shape}")
    if fcn.shape != (len(plda),):
        raise ValueError(f"fcn must have shape ({len(plda)},), got {fcn.shape}")
    if not np.all(np.isin(fcn, (-1,) + FCN_CLASSES)):
        raise ValueError(f"fcn must be −1, {PEDESTRIAN} or {VEHICLE}, got {np.unique(fcn)[:10].tolist()}")
    voted = fcn >= 0
    fused = plda.copy()
    fused[voted] *= 0.5
    fused[np.flatnonzero(voted), fcn[voted]] += 0.5
    return fused
