"""Self-supervised reference labels: the sets S_agree (Eq. 4.6c–h) and S_differ (Eq. 4.7c–f) of the loss.

Notation (classes 0..6 in code = 1..7 in the thesis): φ_k(y_k^p) = 1 when the pLDA argmax of superpixel k
is p; f(y_k^p) = 1 when the FCN saw class p on k (it only ever reports pedestrian or vehicle, so f(y_k^p) = 0
for every other p); v_k = laser hit; "k ∈ RANSAC plane" = on_ground.

    agree:  S_1 ped   = f(ped) ∧ v ∧ ¬ground          differ: S_1 ped   = ¬f(ped)
            S_2 grnd  = φ(ground) ∧ ground                     S_2 grnd  = v ∧ ¬ground
            S_3 veg   = φ(vegetation)                          S_5 sky   = v
            S_4 bldg  = φ(building) ∧ v ∧ ¬ground ∧ ¬f(bldg)   S_6 veh   = ¬f(vehicle)
            S_5 sky   = φ(sky) ∧ ¬v ∧ ¬f(sky)
            S_6 veh   = f(vehicle) ∧ v ∧ ¬ground
Unknown never gets a reference. Tie rule: a superpixel in two agree sets (only possible for an FCN
pedestrian/vehicle that pLDA calls vegetation or building) gets no agree label, since its evidence conflicts.
"""
from __future__ import annotations

import numpy as np

from cqp_env.core.classes import BUILDING, GROUND, N_CLASSES, PEDESTRIAN, SKY, VEGETATION, VEHICLE


def agree_sets(plda: np.ndarray, fcn: np.ndarray, laser_hit: np.ndarray, on_ground: np.ndarray) -> np.ndarray:
    """m×7 bool membership of each superpixel in S_1..S_6 of Eq. 4.6 (column 6, unknown, always False)."""
    phi = np.asarray(plda).argmax(1)[:, None] == np.arange(N_CLASSES)
    f = np.asarray(fcn)[:, None] == np.arange(N_CLASSES)
    v = np.asarray(laser_hit, dtype=bool)
    ground = np.asarray(on_ground, dtype=bool)
    sets = np.zeros((len(v), N_CLASSES), dtype=bool)
    sets[:, PEDESTRIAN] = f[:, PEDESTRIAN] & v & ~ground
    sets[:, GROUND] = phi[:, GROUND] & ground
    sets[:, VEGETATION] = phi[:, VEGETATION]
    sets[:, BUILDING] = phi[:, BUILDING] & v & ~ground & ~f[:, BUILDING]
    sets[:, SKY] = phi[:, SKY] & ~v & ~f[:, SKY]
    sets[:, VEHICLE] = f[:, VEHICLE] & v & ~ground
    return sets


def agree_labels(plda, fcn, laser_hit, on_ground) -> np.ndarray:
    """Reference label per superpixel from S_agree (−1 none); members of several sets are dropped (tie rule)."""
    sets = agree_sets(plda, fcn, laser_hit, on_ground)
    labels = sets.argmax(1)
    labels[sets.sum(1) != 1] = -1
    return labels


def differ_sets(fcn: np.ndarray, laser_hit: np.ndarray, on_ground: np.ndarray) -> np.ndarray:
    """m×7 bool: differ[k, p] means k ∈ S_p of Eq. 4.7, "the label of k is unlikely to be p" (p ∈ ped, ground, sky, vehicle)."""
    fcn = np.asarray(fcn)
    v = np.asarray(laser_hit, dtype=bool)
    ground = np.asarray(on_ground, dtype=bool)
    differ = np.zeros((len(v), N_CLASSES), dtype=bool)
    differ[:, PEDESTRIAN] = fcn != PEDESTRIAN
    differ[:, GROUND] = v & ~ground
    differ[:, SKY] = v
    differ[:, VEHICLE] = fcn != VEHICLE
    return differ
