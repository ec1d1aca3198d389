"""The KITTI 3D object benchmark layout `ROOT/<split>/{image_2,velodyne,calib,label_2}/%06d.*` and its labels."""
from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from cqp_env.sources.frame import Calibration, Frame
from cqp_env.sources.kitti.calibration import read_object_calibration
from cqp_env.sources.kitti.files import KittiFormatError, read_image, read_text, read_velodyne

OBJECT_TYPES = ("Car", "Van", "Truck", "Pedestrian", "Person_sitting", "Cyclist", "Tram", "Misc", "DontCare")


@dataclass(frozen=True)
class ObjectLabel:
    """One line of a KITTI object label file; sizes in metres, `location` = box bottom centre in
    rectified camera coordinates, `rotation_y` about the camera's y axis (radians)."""

    type: str
    truncation: float
    occlusion: int
    alpha: float
    bbox: tuple  # left, top, right, bottom (pixels)
    dimensions: tuple  # h, w, l
    location: tuple  # x, y, z
    rotation_y: float
    score: float | None = None

    def corners(self, calib: Calibration) -> np.ndarray:
        """The box's 8 corners (8×3) in the Velodyne frame: bottom face first, then top face."""
        h, w, l = self.dimensions
        x = np.array([1, 1, -1, -1, 1, 1, -1, -1]) * l / 2
        y = np.array([0, 0, 0, 0, -1, -1, -1, -1]) * h
        z = np.array([1, -1, -1, 1, 1, -1, -1, 1]) * w / 2
        c, s = np.cos(self.rotation_y), np.sin(self.rotation_y)
        rect = np.stack([c * x + s * z, y, -s * x + c * z], axis=1) + np.asarray(self.location)
        return rect_to_velo(rect, calib)

    def contains(self, points: np.ndarray, calib: Calibration) -> np.ndarray:
        """Boolean mask of the Velodyne points (N×3 or N×4) inside the box."""
        rect = velo_to_rect(points[:, :3], calib) - np.asarray(self.location)
        c, s = np.cos(self.rotation_y), np.sin(self.rotation_y)
        along = c * rect[:, 0] - s * rect[:, 2]   # inverse of the rotation in `corners`
        across = s * rect[:, 0] + c * rect[:, 2]
        h, w, l = self.dimensions
        return (np.abs(along) <= l / 2) & (np.abs(across) <= w / 2) & (rect[:, 1] <= 0) & (rect[:, 1] >= -h)


def velo_to_rect(points_xyz: np.ndarray, calib: Calibration) -> np.ndarray:
    """Velodyne points (N×3) to rectified camera coordinates (N×3)."""
    return (calib.R0_rect @ (calib.Tr_velo_to_cam[:, :3] @ points_xyz.T + calib.Tr_velo_to_cam[:, 3:])).T


def rect_to_velo(rect_xyz: np.ndarray, calib: Calibration) -> np.ndarray:
    """Rectified camera coordinates (N×3) back to the Velodyne frame (N×3)."""
    cam = np.linalg.solve(calib.R0_rect, rect_xyz.T) - calib.Tr_velo_to_cam[:, 3:]
    return np.linalg.solve(calib.Tr_velo_to_cam[:, :3], cam).T


def read_object_labels(path) -> list[ObjectLabel]:
    """A KITTI object label file (`label_2/%06d.txt`): 15 fields per object, 16 with a detection score."""
    path = Path(path)
    labels = []
    for number, line in enumerate(read_text(path).splitlines(), 1):
        fields = line.split()
        if not fields:
            continue
        if len(fields) not in (15, 16):
            raise KittiFormatError(f"{path}:{number}: an object label has 15 or 16 fields, got {len(fields)}")
        if fields[0] not in OBJECT_TYPES:
            raise KittiFormatError(f"{path}:{number}: unknown object type {fields[0]!r}")
        try:
            v = [float(f) for f in fields[1:]]
        except ValueError:
            raise KittiFormatError(f"{path}:{number}: an object label field is not a number") from None
        labels.append(ObjectLabel(type=fields[0], truncation=v[0], occlusion=int(v[1]), alpha=v[2],
                                  bbox=tuple(v[3:7]), dimensions=tuple(v[7:10]), location=tuple(v[10:13]),
                                  rotation_y=v[13], score=v[14] if len(v) == 15 else None))
    return labels


class ObjectDataset:
    """The KITTI 3D object benchmark `ROOT/<split>/{image_2,velodyne,calib,label_2}/%06d.*`.

    Frames are the ids found in `velodyne/`, in order; `frame(i)` reads the i-th, `labels(i)` its boxes.

    >>> data = ObjectDataset("kitti_object")                         # doctest: +SKIP
    >>> [label.type for label in data.labels(1)][:3]                 # doctest: +SKIP
    ['Truck', 'Car', 'Cyclist']
    """

    provenance = "real"
    has_scans = True

    def __init__(self, root, split: str = "training"):
        self.root = Path(root)
        self.path = self.root / split
        scans = self.path / "velodyne"
        if not scans.is_dir():
            raise KittiFormatError(f"{scans}: folder is missing (not a KITTI object dataset)")
        names = sorted(p.stem for p in scans.glob("*.bin"))
        bad = [n for n in names if not re.fullmatch(r"\d{6}", n)]
        if bad:
            raise KittiFormatError(f"{scans / (bad[0] + '.bin')}: KITTI object files are named %06d.bin")
        if not names:
            raise KittiFormatError(f"{scans}: holds no scans")
        self.ids = [int(n) for n in names]

    @property
    def identity(self) -> str:
        """Stable description of this dataset for cache keys: layout, resolved path and frame ids."""
        return f"kitti-object:{self.path.resolve()}#frames={len(self)}:{self.ids[0]}-{self.ids[-1]}"

    def __len__(self) -> int:
        return len(self.ids)

    def __iter__(self):
        return (self.frame(i) for i in range(len(self)))

    def file(self, folder: str, index: int, suffix: str) -> Path:
        """Path of the i-th frame in `folder` (image_2, velodyne, calib or label_2)."""
        if not 0 <= index < len(self):
            raise IndexError(f"{self.path}: frame {index} out of range 0..{len(self) - 1}")
        return self.path / folder / f"{self.ids[index]:06d}{suffix}"

    def calibration(self, index: int) -> Calibration:
        """Camera-2 calibration of the i-th frame (object frames come from different recording days)."""
        return read_object_calibration(self.file("calib", index, ".txt"))

    def frame(self, index: int) -> Frame:
        """Read the i-th frame: image, scan and calibration (the object benchmark has no pixel labels)."""
        image = read_image(self.file("image_2", index, ".png"))
        points = read_velodyne(self.file("velodyne", index, ".bin"))
        return Frame(image=image, points=points, calib=self.calibration(index), drive=self.path.name,
                     index=self.ids[index], meta={"source": "kitti_object", "provenance": self.provenance})

    def labels(self, index: int) -> list[ObjectLabel]:
        """The object labels of the i-th frame."""
        return read_object_labels(self.file("label_2", index, ".txt"))
