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

Beside the thesis's rule (`thesis`, the default) the laser rules take ground, vegetation, building and sky
from what the laser's geometry shows (`laser_classes`, from FrameProblem.laser_stats) instead of pLDA's
argmax: `laser` from the geometry alone, `laser-plda` where the geometry and pLDA's argmax agree. Pedestrian
and vehicle stay the FCN's (the FCN is their independent witness); S_differ's S_vehicle leaves out
superpixels of vehicle-sized laser clusters (docs/oracle.md "Laser references").
"""
from __future__ import annotations

import numpy as np

from cqp_env.core.classes import BUILDING, GROUND, N_CLASSES, PEDESTRIAN, SKY, VEGETATION, VEHICLE
from cqp_env.core.problem import LASER_STATS

REFERENCE_RULES = ("thesis", "laser", "laser-plda")
# the laser's geometric witness (chosen on training worlds, docs/results/2026-12-25-laser-references.md)
MIN_POINTS = 3                # non-ground points a superpixel needs for its geometry to count
BUILDING_SCATTER = 0.01       # a wall: mean scatter λ3/λ1 below this, ...
WALL_VERTICALITY = 0.1        # ... mean |n_z| below this (a vertical surface) ...
BUILDING_TOP = 1.2            # ... and its highest point at least this high above the ground (m)
VEGETATION_SCATTER = 0.03     # foliage: mean scatter at least this ...
VEGETATION_HEIGHT = 2.0       # ... at a mean height above the ground of at least this (m)
VEHICLE_LENGTH = (2.5, 6.0)   # a vehicle-sized laser cluster: length (m) within this ...
VEHICLE_TOP = (1.0, 2.0)      # ... and top above the ground (m) within this
_COLUMN = {name: c for c, name in enumerate(LASER_STATS)}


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
    return set_labels(agree_sets(plda, fcn, laser_hit, on_ground))


def set_labels(sets: np.ndarray) -> np.ndarray:
    """The label of each superpixel in exactly one of the m×7 agree sets, −1 for none or several (tie rule)."""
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


def laser_classes(laser_stats: np.ndarray, on_ground: np.ndarray) -> np.ndarray:
    """The class the laser's geometry shows on each superpixel, −1 where it shows none: ground on the RANSAC
    plane; sky where it looks (sky view) and nothing returns; vehicle on a vehicle-sized cluster; else, with
    ≥ MIN_POINTS non-ground points, building on a tall vertical planar patch and vegetation on a high scattered
    one."""
    column = {name: laser_stats[:, c] for name, c in _COLUMN.items()}
    with np.errstate(invalid="ignore"):  # NaN (undefined) compares False
        shaped = (column["nonground"] >= MIN_POINTS) & np.isfinite(column["scatter"])
        vehicle = shaped & _within(column["cluster_length"], VEHICLE_LENGTH) & _within(column["cluster_top"], VEHICLE_TOP)
        building = shaped & (column["scatter"] < BUILDING_SCATTER) & (column["verticality"] < WALL_VERTICALITY) \
            & (column["top"] >= BUILDING_TOP)
        vegetation = shaped & (column["scatter"] >= VEGETATION_SCATTER) & (column["height"] >= VEGETATION_HEIGHT)
    classes = np.full(len(laser_stats), -1, dtype=np.int64)
    classes[vegetation] = VEGETATION
    classes[building] = BUILDING
    classes[vehicle] = VEHICLE
    classes[(column["returns"] == 0) & (column["sky_view"] == 1)] = SKY
    classes[np.asarray(on_ground, dtype=bool)] = GROUND
    return classes


def _within(values, bounds) -> np.ndarray:
    return (values >= bounds[0]) & (values <= bounds[1])


def rule_references(problem, rule: str = "thesis"):
    """(agree labels, differ sets) of a FrameProblem under reference rule `rule` (REFERENCE_RULES); `thesis` is
    the problem's own (Eq. 4.6/4.7), the laser rules need its laser_stats."""
    if rule not in REFERENCE_RULES:
        raise ValueError(f"references: unknown rule {rule!r} (known: {', '.join(REFERENCE_RULES)})")
    if rule == "thesis":
        return problem.agree, problem.differ
    if problem.laser_stats is None:
        raise ValueError(f"references={rule!r} needs the problem's laser statistics, and "
                         f"{problem.meta.get('drive', 'this problem')}#{problem.meta.get('index', '?')} has none "
                         "(random problems, scanless frames, or prepared before pipeline version 3: prepare it again)")
    shown = laser_classes(problem.laser_stats, problem.on_ground)
    sets = agree_sets(problem.plda, problem.fcn, problem.laser_hit, problem.on_ground)
    phi = problem.plda.argmax(1)
    for p in (GROUND, VEGETATION, BUILDING, SKY):
        sets[:, p] = (shown == p) & ((phi == p) if rule == "laser-plda" else True)
    differ = problem.differ.copy()
    differ[:, VEHICLE] &= shown != VEHICLE
    return set_labels(sets), differ
