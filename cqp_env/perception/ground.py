"""Ground plane of a Velodyne scan by RANSAC, accepted only when near-horizontal at the expected height.

Chapter 3.3.4: the ground plane is removed before Euclidean clustering, and its points decide which
superpixels lie "in the RANSAC plane" for the reference labels of Eq. 4.6/4.7.

RANSAC is vectorised numpy on a seeded generator, so the same scan and seed give the same plane bit for
bit. open3d's `segment_plane` was used before: its worker threads race for the best model, and the same
scan and seed gave ground heights of −1.676, −1.699 or −1.704 m from run to run (open3d 0.20, even with
OMP_NUM_THREADS=1).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


class GroundPlaneError(RuntimeError):
    """No plane of the scan is near-horizontal at the expected sensor height."""


@dataclass(frozen=True)
class GroundPlane:
    """The plane n·x + d = 0 (unit normal pointing up) and the scan's points within `distance` of it."""

    normal: np.ndarray
    offset: float
    inliers: np.ndarray  # bool per input point
    distance: float
    fitted: bool = True  # False: the nominal plane used when RANSAC found no acceptable one

    @property
    def height(self) -> float:
        """z of the plane below the sensor origin (≈ −1.73 m for KITTI's Velodyne on flat ground)."""
        return -self.offset / self.normal[2]

    @property
    def tilt_deg(self) -> float:
        """Angle between the plane normal and the z axis, in degrees."""
        return float(np.degrees(np.arccos(np.clip(abs(self.normal[2]), 0.0, 1.0))))

    def signed_distance(self, xyz: np.ndarray) -> np.ndarray:
        """Height of each point above the plane (metres)."""
        return np.asarray(xyz)[:, :3] @ self.normal + self.offset


def nominal_ground_plane(xyz: np.ndarray, expected_height: float = -1.73, distance: float = 0.2) -> GroundPlane:
    """The horizontal plane z = expected_height, the fall-back when a scan has no acceptable RANSAC plane."""
    normal = np.array([0.0, 0.0, 1.0])
    offset = -expected_height
    inliers = np.abs(np.asarray(xyz)[:, 2] - expected_height) < distance
    return GroundPlane(normal, offset, inliers, distance, fitted=False)


def fit_ground_plane(
    xyz: np.ndarray,
    distance: float = 0.2,
    expected_height: float = -1.73,
    height_tolerance: float = 0.5,
    max_tilt_deg: float = 12.0,
    max_attempts: int = 4,
    iterations: int = 200,
    sample_points: int = 10000,
    seed: int = 0,
) -> GroundPlane:
    """Largest RANSAC plane that is near-horizontal at `expected_height`; other planes (walls) are set aside and retried.

    RANSAC runs on a seeded random sample of `sample_points` points (the plane of a 120k-point scan is as
    well determined by 10k); the accepted plane is refined by least squares on its inliers among all
    points. Raises GroundPlaneError when no plane qualifies.
    """
    xyz = np.asarray(xyz, dtype=np.float64)[:, :3]
    for name, value in (("distance", distance), ("height_tolerance", height_tolerance), ("max_tilt_deg", max_tilt_deg)):
        if not value > 0:
            raise ValueError(f"fit_ground_plane: {name} must be > 0, got {value!r}")
    if len(xyz) < 3 or not np.all(np.isfinite(xyz)):
        raise GroundPlaneError(f"fit_ground_plane: need ≥ 3 finite points, got {len(xyz)} points")

    rng = np.random.default_rng(seed)
    remaining = np.arange(len(xyz))
    if len(remaining) > sample_points:
        remaining = np.sort(rng.choice(len(xyz), sample_points, replace=False))
    rejected = []
    for _ in range(max_attempts):
        if len(remaining) < 3:
            break
        found = ransac_plane(xyz[remaining], distance, iterations, rng)
        if found is None:
            break
        normal, offset, found = found
        tilt = np.degrees(np.arccos(min(1.0, normal[2])))
        height = -offset / normal[2] if abs(normal[2]) > 1e-6 else np.inf
        if tilt <= max_tilt_deg and abs(height - expected_height) <= height_tolerance:
            return _refined(xyz, xyz[remaining[found]], distance)
        rejected.append(f"tilt {tilt:.1f}°, height {height:.2f} m, {len(found)} points")
        remaining = np.delete(remaining, found)
    raise GroundPlaneError(
        f"fit_ground_plane: no plane within {max_tilt_deg}° of horizontal at z = {expected_height} ± {height_tolerance} m "
        f"among {len(xyz)} points; rejected planes: {rejected or 'none found'}"
    )


def ransac_plane(xyz: np.ndarray, distance: float, iterations: int, rng: np.random.Generator, chunk: int = 50):
    """The plane through 3 sampled points with the most points within `distance`, over `iterations` samples.

    Returns (unit normal with n_z ≥ 0, offset d of n·x + d = 0, indices of its inliers), or None when every
    sample is degenerate. Ties go to the earliest sample, so the result depends on `rng` alone.
    """
    triples = xyz[rng.integers(0, len(xyz), (iterations, 3))]
    normals = np.cross(triples[:, 1] - triples[:, 0], triples[:, 2] - triples[:, 0])
    length = np.linalg.norm(normals, axis=1)
    valid = length > 1e-12
    if not valid.any():
        return None
    normals = np.where(valid[:, None], normals, 0.0) / np.where(valid, length, 1.0)[:, None]
    normals *= np.where(normals[:, 2] < 0, -1.0, 1.0)[:, None]
    offsets = -np.einsum("ij,ij->i", normals, triples[:, 0])
    counts = np.concatenate([
        (np.abs(xyz @ normals[start:start + chunk].T + offsets[start:start + chunk]) < distance).sum(axis=0)
        for start in range(0, iterations, chunk)])
    counts[~valid] = -1
    best = int(np.argmax(counts))
    inliers = np.flatnonzero(np.abs(xyz @ normals[best] + offsets[best]) < distance)
    return normals[best], float(offsets[best]), inliers


def _refined(xyz: np.ndarray, support: np.ndarray, distance: float) -> GroundPlane:
    """Least-squares plane through the RANSAC inliers, with the inliers recomputed over every point."""
    centre = support.mean(0)
    normal = np.linalg.svd(support - centre, full_matrices=False)[2][-1]
    if normal[2] < 0:
        normal = -normal
    offset = -float(normal @ centre)
    inliers = np.abs(xyz @ normal + offset) < distance
    return GroundPlane(normal, offset, inliers, distance)
