"""The route's centre line: the street is laid out straight along the road coordinate s (x in the layout)
and bent onto a meandering centre line y = Y(s), a sum of sinusoids whose curvature never exceeds the
profile's `street.bend` (1/m). Bending maps layout point (s, y, z) to C(s) + y·n(s), with C(s) = (s, Y(s))
and n(s) the left normal, so distances across the road are kept and textures (uv) are unchanged."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .profile import Profile
from .rng import generator

WAVELENGTHS = (1100.0, 530.0, 310.0)   # metres; phases and shares are drawn per drive


@dataclass(frozen=True)
class Route:
    """Y(s) = Σ a_i sin(2π s / λ_i + φ_i)."""

    amplitude: np.ndarray
    wavelength: np.ndarray
    phase: np.ndarray

    def _terms(self, s):
        s = np.asarray(s, dtype=np.float64)[..., None]
        k = 2 * np.pi / self.wavelength
        return k, k * s + self.phase

    def offset(self, s):
        _, arg = self._terms(s)
        return (self.amplitude * np.sin(arg)).sum(axis=-1)

    def heading(self, s):
        """Direction of the centre line at s (rad from +x)."""
        k, arg = self._terms(s)
        return np.arctan((self.amplitude * k * np.cos(arg)).sum(axis=-1))

    def bend(self, points, origin_x: float = 0.0):
        """Layout points N×3 (x relative to origin_x) → world points relative to (origin_x, 0, 0)."""
        s = points[:, 0].astype(np.float64) + origin_x
        theta = self.heading(s)
        y = points[:, 1].astype(np.float64)
        out = np.empty((len(points), 3), np.float64)
        out[:, 0] = s - origin_x - np.sin(theta) * y
        out[:, 1] = self.offset(s) + np.cos(theta) * y
        out[:, 2] = points[:, 2]
        return out

    def bend_pose(self, pose_layout: np.ndarray) -> np.ndarray:
        """A 4×4 layout pose → the world pose: position bent, rotated by the road's heading there."""
        return self.bend_poses(pose_layout[None])[0]

    def bend_poses(self, poses: np.ndarray, origin_x: float = 0.0) -> np.ndarray:
        """Layout poses K×4×4 (absolute x) → world poses relative to (origin_x, 0, 0)."""
        theta = self.heading(poses[:, 0, 3])
        c, s = np.cos(theta), np.sin(theta)
        turn = np.zeros((len(poses), 3, 3))
        turn[:, 0, 0], turn[:, 0, 1], turn[:, 1, 0], turn[:, 1, 1], turn[:, 2, 2] = c, -s, s, c, 1.0
        out = np.zeros_like(poses, dtype=np.float64)
        out[:, :3, :3] = np.einsum("kij,kjl->kil", turn, poses[:, :3, :3])
        position = poses[:, :3, 3].copy()
        position[:, 0] -= origin_x
        out[:, :3, 3] = self.bend(position, origin_x)
        out[:, 3, 3] = 1.0
        return out


def route(profile: Profile, seed: int) -> Route:
    """Draw the drive's centre line; curvature |Y''| ≤ the profile's bend."""
    rng = generator(seed, "drive", 2)
    bend = profile.street.bend.draw(rng)
    wavelength = np.array(WAVELENGTHS) * rng.uniform(0.8, 1.25, len(WAVELENGTHS))
    share = rng.dirichlet(np.ones(len(WAVELENGTHS)))
    amplitude = share * bend * wavelength ** 2 / (4 * np.pi ** 2)
    return Route(amplitude, wavelength, rng.uniform(0, 2 * np.pi, len(WAVELENGTHS)))
