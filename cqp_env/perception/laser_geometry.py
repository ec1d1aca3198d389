"""Per-superpixel laser geometry: what the laser shows of a superpixel whatever the light, for the laser
references (cqp_env.perception.references, docs/oracle.md "Laser references").

Local shape follows the eigenvalues λ1 ≥ λ2 ≥ λ3 of the covariance of each point's neighbours (Weinmann et
al., ISPRS J. 2015): linearity (λ1 − λ2)/λ1, planarity (λ2 − λ3)/λ1, scatter λ3/λ1 (a plane: 0, an isotropic
blob: 1), and verticality |n_z| of the normal n (the eigenvector of λ3: 0 on a wall, 1 on a road or a roof).
Heights are above the RANSAC ground plane; a laser cluster's extent is its length and width along its
principal axes in the horizontal plane and its top above the ground. "Sky view" is where the laser looks
and nothing it could reach is hidden: every pixel's ray lies below the top laser ring and does not come
down to the ground plane, so no return there means nothing within the laser's range.
"""
from __future__ import annotations

import functools

import numpy as np
from scipy.spatial import cKDTree

from cqp_env.core.problem import LASER_STATS
from cqp_env.perception.association import majority_cluster
# the compiled loops (numba: covariances, their shape, pixel sums) are imported inside the functions that use them: numba takes
# a second to load and `cqp-env --help` must not pay for it

COLUMN = {name: c for c, name in enumerate(LASER_STATS)}


def eigen_shape(covariance: np.ndarray) -> np.ndarray:
    """N×4 (linearity, planarity, scatter, verticality) of N 3×3 covariances; NaN where λ1 = 0.

    In closed form (cqp_env.perception.closed_form_shape, within 1e-13 of LAPACK's), LAPACK's eigh for the
    matrices with two eigenvalues too close for it."""
    from cqp_env.perception.closed_form_shape import closed_form_shape

    covariance = np.ascontiguousarray(covariance, dtype=np.float64)
    shape, settled = closed_form_shape(covariance)
    if not settled.all():
        shape[~settled] = lapack_shape(covariance[~settled])
    return shape


def lapack_shape(covariance: np.ndarray) -> np.ndarray:
    """eigen_shape by LAPACK's eigh (one call per matrix): the reference the closed form is held to."""
    values, vectors = np.linalg.eigh(covariance)  # ascending: λ3, λ2, λ1
    l3, l2, l1 = np.clip(values, 0.0, None).T
    with np.errstate(divide="ignore", invalid="ignore"):
        shape = np.stack([(l1 - l2) / l1, (l2 - l3) / l1, l3 / l1, np.abs(vectors[:, 2, 0])], axis=1)
    shape[~(l1 > 0)] = np.nan
    return shape


def local_shape(xyz: np.ndarray, neighbours: int = 10, radius: float = 0.5, min_neighbours: int = 5) -> np.ndarray:
    """N×4 eigen_shape of each point's `neighbours` nearest points (itself included) within `radius` metres;
    NaN for a point with fewer than `min_neighbours` there (the covariances in one compiled pass,
    cqp_env.perception.neighbour_covariance; their eigen-decomposition only where they count)."""
    from cqp_env.perception.neighbour_covariance import neighbour_covariances

    xyz = np.asarray(xyz, dtype=np.float64)[:, :3]
    if len(xyz) == 0:
        return np.zeros((0, 4))
    distance, index = cKDTree(xyz).query(xyz, k=min(neighbours, len(xyz)), distance_upper_bound=radius)
    covariance, count = neighbour_covariances(xyz, distance.reshape(len(xyz), -1), index.reshape(len(xyz), -1))
    shape = np.full((len(xyz), 4), np.nan)
    enough = count >= min_neighbours
    shape[enough] = eigen_shape(covariance[enough])
    return shape


def cluster_extents(xyz: np.ndarray, height: np.ndarray, cluster: np.ndarray) -> np.ndarray:
    """K×3 (length, width, top) of clusters 0..K−1: extents along the principal axes of the points' horizontal
    positions (length ≥ width) and the highest point's height above the ground."""
    xyz, height, cluster = np.asarray(xyz, dtype=np.float64), np.asarray(height, dtype=np.float64), np.asarray(cluster)
    extents = np.zeros((int(cluster.max(initial=-1)) + 1, 3))
    for c in range(len(extents)):
        flat = xyz[cluster == c, :2]
        axes = np.linalg.eigh(np.cov(flat.T))[1] if len(flat) > 2 else np.eye(2)
        along = flat @ axes
        extents[c] = [np.ptp(along[:, 1]), np.ptp(along[:, 0]), height[cluster == c].max()]
    return extents


def pixel_rays(calib, image_shape) -> np.ndarray:
    """H×W×3 unit directions, in the Velodyne frame, of camera 2's ray through each pixel's centre (read-only;
    computed once per calibration and image size, as a drive's frames share them)."""
    matrices = (calib.P2, calib.R0_rect, calib.Tr_velo_to_cam)
    return _rays(tuple(np.asarray(a, dtype=np.float64).tobytes() for a in matrices), tuple(image_shape[:2]))


@functools.lru_cache(maxsize=2)
def _rays(matrices: tuple, image_shape: tuple) -> np.ndarray:
    P2, R0_rect, Tr_velo_to_cam = (np.frombuffer(m).reshape(shape) for m, shape in zip(matrices, ((3, 4), (3, 3), (3, 4))))
    rows, cols = np.mgrid[0:image_shape[0], 0:image_shape[1]]
    pixels = np.stack([cols.ravel() + 0.5, rows.ravel() + 0.5, np.ones(rows.size)])
    rectified = np.linalg.solve(P2[:, :3], pixels)
    rotation = R0_rect @ Tr_velo_to_cam[:, :3]  # velo → rectified camera
    rays = np.linalg.solve(rotation, rectified).T
    rays = (rays / np.linalg.norm(rays, axis=1, keepdims=True)).reshape(*image_shape, 3)
    rays.setflags(write=False)
    return rays


def sky_view(rays: np.ndarray, superpixels: np.ndarray, m: int, normal: np.ndarray, top_deg: float) -> np.ndarray:
    """m bool: every pixel of the superpixel looks along a ray at most `top_deg` above the sensor's horizontal
    (below the top laser ring) that does not come down to the ground plane of unit normal `normal`."""
    from cqp_env.perception.pixel_sums import all_pixels

    inside = (rays[..., 2] <= np.sin(np.radians(top_deg))) & (rays @ np.asarray(normal) >= 0)
    return all_pixels(superpixels, inside, m)  # a superpixel with one pixel outside has no sky view


def superpixel_laser_stats(superpixels: np.ndarray, m: int, row: np.ndarray, col: np.ndarray, xyz: np.ndarray,
                           ground: np.ndarray, cluster: np.ndarray, height: np.ndarray, shape: np.ndarray,
                           returns: np.ndarray, view: np.ndarray) -> np.ndarray:
    """m×len(LASER_STATS) of a frame: `returns` (all returns on the superpixel, at any range) and `view` (its sky
    view) as given; over its projected non-ground points (pixel row/col, xyz, ground flag, cluster id or −1,
    height above the plane, `local_shape` of the non-ground ones, in their order) their number, mean and top
    height, mean local shape, and the extent of the cluster holding most of them. NaN where a superpixel has no
    such point (or cluster)."""
    stats = np.full((m, len(LASER_STATS)), np.nan)
    stats[:, COLUMN["returns"]] = returns
    stats[:, COLUMN["sky_view"]] = view
    above = ~np.asarray(ground, dtype=bool)
    sp = superpixels[row[above], col[above]].astype(np.int64)
    height, cluster = np.asarray(height)[above], np.asarray(cluster)[above]
    count = np.bincount(sp, minlength=m)
    stats[:, COLUMN["nonground"]] = count
    hit = count > 0
    stats[hit, COLUMN["height"]] = np.bincount(sp, weights=height, minlength=m)[hit] / count[hit]
    top = np.full(m, -np.inf)
    np.maximum.at(top, sp, height)
    stats[hit, COLUMN["top"]] = top[hit]
    defined = np.isfinite(shape[:, 0])
    shaped = np.bincount(sp[defined], minlength=m)
    for k, name in enumerate(("linearity", "planarity", "scatter", "verticality")):
        total = np.bincount(sp[defined], weights=shape[defined, k], minlength=m)
        stats[shaped > 0, COLUMN[name]] = total[shaped > 0] / shaped[shaped > 0]
    owner, owner_cluster, _ = majority_cluster(sp, cluster)
    extents = cluster_extents(np.asarray(xyz)[above][cluster >= 0], height[cluster >= 0], cluster[cluster >= 0])
    if len(owner):
        stats[owner, COLUMN["cluster_length"]:COLUMN["cluster_top"] + 1] = extents[owner_cluster]
    return stats
