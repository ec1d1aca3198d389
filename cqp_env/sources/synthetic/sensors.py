"""The simulated KITTI rig: camera 2 (KITTI's 2011-09-26 calibration) and an HDL-64E-like scanner, as rays."""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from ..frame import Calibration
from .profile import Profile
from .rng import generator

IMAGE_WIDTH, IMAGE_HEIGHT = 1242, 375
VELODYNE_HEIGHT = 1.73        # metres above the road
LIDAR_MIN_RANGE = 2.5         # returns off the ego vehicle's own roof are discarded, as in KITTI
N_BEAMS = 64
SWEEP_RATE = 10.0             # revolutions per second

# KITTI raw 2011_09_26: P_rect_02, R_rect_00 (calib_cam_to_cam.txt) and R, T (calib_velo_to_cam.txt)
P2 = np.array([[7.215377e+02, 0.0, 6.095593e+02, 4.485728e+01],
               [0.0, 7.215377e+02, 1.728540e+02, 2.163791e-01],
               [0.0, 0.0, 1.0, 2.745884e-03]])
R0_RECT = np.array([[9.999239e-01, 9.837760e-03, -7.445048e-03],
                    [-9.869795e-03, 9.999421e-01, -4.278459e-03],
                    [7.402527e-03, 4.351614e-03, 9.999631e-01]])
VELO_TO_CAM_R = np.array([[7.533745e-03, -9.999714e-01, -6.166020e-04],
                          [1.480249e-02, 7.280733e-04, -9.998902e-01],
                          [9.998621e-01, 7.523790e-03, 1.480755e-02]])
VELO_TO_CAM_T = np.array([-4.069766e-03, -7.631618e-02, -2.717806e-01])


def kitti_calibration() -> Calibration:
    """The rig's calibration in KITTI's conventions (Velodyne x forward, y left, z up; camera x right, y down)."""
    return Calibration(P2=P2.copy(), R0_rect=R0_RECT.copy(),
                       Tr_velo_to_cam=np.column_stack([VELO_TO_CAM_R, VELO_TO_CAM_T]))


@lru_cache(maxsize=2)
def camera_rays(width=IMAGE_WIDTH, height=IMAGE_HEIGHT):
    """Origin (3,) and unit directions (H·W × 3) of camera-2 pixel-centre rays, in the Velodyne frame."""
    K, p4 = P2[:, :3], P2[:, 3]
    centre_rect = -np.linalg.solve(K, p4)
    to_velo = VELO_TO_CAM_R.T @ R0_RECT.T        # rectified camera -> Velodyne rotation
    origin = VELO_TO_CAM_R.T @ (R0_RECT.T @ centre_rect - VELO_TO_CAM_T)
    u, v = np.meshgrid(np.arange(width, dtype=np.float64), np.arange(height, dtype=np.float64))
    pixels = np.stack([u.ravel(), v.ravel(), np.ones(u.size)])
    directions = (to_velo @ np.linalg.solve(K, pixels)).T
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    origin, directions = origin.astype(np.float32), directions.astype(np.float32)
    origin.setflags(write=False)
    directions.setflags(write=False)
    return origin, directions


def beam_elevations_deg() -> np.ndarray:
    """The 64 beam elevations of an HDL-64E: upper block +2° to −8.33°, lower block −8.83° to −24.8°."""
    return np.concatenate([np.linspace(2.0, -8.33, 32), np.linspace(-8.83, -24.8, 32)])


def lidar_columns(horizontal_resolution_deg: float) -> int:
    """Firings per revolution for a horizontal resolution (the scan has 64 × this many rays)."""
    if not (0.01 <= horizontal_resolution_deg <= 10.0):
        raise ValueError(f"horizontal_resolution_deg must be in [0.01, 10], got {horizontal_resolution_deg!r}")
    return int(round(360.0 / horizontal_resolution_deg))


@lru_cache(maxsize=4)
def lidar_rays(horizontal_resolution_deg: float):
    """Unit directions (64·C × 3) in the Velodyne frame, ring-major from the top beam, each ring sweeping
    from behind the car clockwise (seen from above) once around; and the ring index of each ray."""
    columns = lidar_columns(horizontal_resolution_deg)
    elevation = np.radians(beam_elevations_deg())[:, None]
    azimuth = np.pi - 2 * np.pi * (np.arange(columns) + 0.5) / columns
    azimuth = np.broadcast_to(azimuth[None, :], (N_BEAMS, columns))
    directions = np.stack([np.cos(elevation) * np.cos(azimuth), np.cos(elevation) * np.sin(azimuth),
                           np.broadcast_to(np.sin(elevation), azimuth.shape)], axis=-1).reshape(-1, 3)
    directions = directions.astype(np.float32)
    ring = np.repeat(np.arange(N_BEAMS), columns)
    directions.setflags(write=False)
    ring.setflags(write=False)
    return directions, ring


def sweep_times(horizontal_resolution_deg: float) -> np.ndarray:
    """Firing time of each column relative to the frame (s): the 10 Hz sweep starts behind the car and
    faces forward at t = 0, when camera 2 is triggered (as KITTI's rig does)."""
    columns = lidar_columns(horizontal_resolution_deg)
    return ((np.arange(columns) + 0.5) / columns - 0.5) / SWEEP_RATE


@dataclass(frozen=True)
class LaserModel:
    """What makes a return: a working laser (ring) and a hit within range (`in_range`), then no random
    dropout, glass not letting the beam through, an echo not too weak (`returns`); and the range noise (m)."""

    range_noise: float
    dropout: float
    weak_return: float
    beam_gain: np.ndarray      # (64,) intensity gain of each laser, as an HDL-64E's uncalibrated beams
    max_range: float
    live_rings: np.ndarray     # (64,) bool: False for a laser (ring) that gives no returns
    glass_pass: float = 0.7

    def in_range(self, t, ring):
        """Which rays (hit distance t, inf for none; ring index) hit within range on a working laser."""
        return np.isfinite(t) & (t <= self.max_range) & (t >= LIDAR_MIN_RANGE) & self.live_rings[ring]

    def returns(self, reflectance, glass, cos_incidence, distance, u):
        """Which hits give a return; `u` is 3×N uniform draws in [0, 1)."""
        signal = reflectance * np.maximum(cos_incidence, 0.05) * (20.0 / np.maximum(distance, 20.0)) ** 2
        return (u[0] >= self.dropout) & ~(glass & (u[1] < self.glass_pass)) & (signal > self.weak_return * (0.5 + u[2]))


def laser_model(profile: Profile, seed: int) -> LaserModel:
    """Draw the drive's scanner effects from the profile; which rings are dead is drawn once per drive."""
    rng = generator(seed, "light", 2)
    lp = profile.lidar
    gains = np.clip(np.random.default_rng(64).normal(1.0, 0.12, N_BEAMS), 0.7, 1.3).astype(np.float32)
    range_noise, dropout = lp.range_noise.draw(rng), min(1.0, lp.dropout.draw(rng))
    weak_return = lp.weak_return.draw(rng)
    max_range, dead = lp.max_range.draw(rng), int(round(min(1.0, lp.ring_dropout.draw(rng)) * N_BEAMS))
    live = np.ones(N_BEAMS, bool)
    live[generator(seed, "light", 3).permutation(N_BEAMS)[:dead]] = False
    return LaserModel(range_noise, dropout, weak_return, gains, max_range, live)
