"""`Frame`: one synchronised camera image and Velodyne scan with calibration, as every source yields it."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass
class Calibration:
    """KITTI camera-2 calibration: P2 (3×4), R0_rect (3×3), Tr_velo_to_cam (3×4)."""

    P2: np.ndarray
    R0_rect: np.ndarray
    Tr_velo_to_cam: np.ndarray

    def __post_init__(self):
        for name, shape in (("P2", (3, 4)), ("R0_rect", (3, 3)), ("Tr_velo_to_cam", (3, 4))):
            value = np.asarray(getattr(self, name), dtype=np.float64)
            if value.shape != shape or not np.all(np.isfinite(value)):
                raise ValueError(f"Calibration.{name} must be a finite {shape} matrix, got {value.shape}")
            setattr(self, name, value)

    def velo_to_image(self, points_xyz: np.ndarray):
        """Project Velodyne points (N×3) to camera-2 pixels: returns (uv N×2, depth N) with depth in metres."""
        homogeneous = np.hstack([points_xyz[:, :3], np.ones((len(points_xyz), 1))])
        cam = self.R0_rect @ (self.Tr_velo_to_cam @ homogeneous.T)
        pix = self.P2 @ np.vstack([cam, np.ones((1, cam.shape[1]))])
        depth = pix[2]
        with np.errstate(divide="ignore", invalid="ignore"):
            uv = (pix[:2] / depth).T
        return uv, depth


@dataclass
class Frame:
    """A camera image (H×W×3 uint8) and scan (N×4 float32: x, y, z, reflectance) with calibration.

    A scanless frame (a labelled image without laser) has 0×4 `points` and may have no `calib` (None).

    `labels` is the optional ground-truth class image (H×W uint8, 255 = unlabelled) and
    `point_labels` the optional per-point class (N uint8), both with the ids of `cqp_env.classes`.
    """

    image: np.ndarray
    points: np.ndarray
    calib: Calibration | None
    drive: str = ""
    index: int = 0
    timestamp: float = 0.0
    labels: np.ndarray | None = None
    point_labels: np.ndarray | None = None
    meta: dict = field(default_factory=dict)

    def __post_init__(self):
        if self.image.ndim != 3 or self.image.shape[2] != 3 or self.image.dtype != np.uint8:
            raise ValueError(f"Frame.image must be H×W×3 uint8, got {self.image.shape} {self.image.dtype}")
        if self.points.ndim != 2 or self.points.shape[1] != 4:
            raise ValueError(f"Frame.points must be N×4, got {self.points.shape}")
        if self.calib is None and len(self.points):
            raise ValueError(f"Frame.calib is needed to project its {len(self.points)} points")
        if self.labels is not None and self.labels.shape != self.image.shape[:2]:
            raise ValueError(f"Frame.labels must be {self.image.shape[:2]}, got {self.labels.shape}")
        if self.point_labels is not None and self.point_labels.shape != (len(self.points),):
            raise ValueError(f"Frame.point_labels must have {len(self.points)} entries, got {self.point_labels.shape}")

    @property
    def has_scan(self) -> bool:
        """Whether the frame has laser points (a scanless frame has no laser constraints or references)."""
        return len(self.points) > 0
