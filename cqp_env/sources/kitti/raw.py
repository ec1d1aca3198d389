"""The KITTI raw-drive layout `ROOT/<date>/<date>_drive_<id>_sync`, read frame by frame into `Frame`s."""
from __future__ import annotations

import os
import re
from datetime import datetime
from functools import cached_property
from pathlib import Path

import numpy as np

from cqp_env.sources.frame import Frame
from cqp_env.sources.kitti.calibration import read_raw_calibration
from cqp_env.sources.kitti.files import (
    KittiFormatError,
    read_image,
    read_label_image,
    read_point_labels,
    read_text,
    read_velodyne,
)
from cqp_env.sources.kitti.oxts import OXTS_FIELDS, oxts_pose, read_oxts

TIME_FORMAT = "%Y-%m-%d %H:%M:%S"


def read_timestamps(path, day: datetime) -> np.ndarray:
    """KITTI `timestamps.txt` (`YYYY-MM-DD HH:MM:SS.fffffffff` per line) as seconds since midnight of `day`."""
    path = Path(path)
    seconds = []
    for number, line in enumerate(read_text(path).splitlines(), 1):
        if not line.strip():
            continue
        stamp, _, fraction = line.strip().partition(".")
        try:
            whole = datetime.strptime(stamp, TIME_FORMAT)
            if fraction and not fraction.isdigit():
                raise ValueError
        except ValueError:
            raise KittiFormatError(f"{path}:{number}: not a KITTI timestamp: {line.strip()!r}") from None
        seconds.append((whole - day).total_seconds() + (float("0." + fraction) if fraction else 0.0))
    return np.array(seconds)


DRIVE_NAME = re.compile(r"^(?P<date>\d{4}_\d{2}_\d{2})_drive_(?P<drive>.+)_sync$")
# left in a drive folder by `cqp-env synth`: the frames are simulated (models are chosen by provenance: docs/design.md "Models and provenance")
SIMULATED_MARKER = "simulated-by-cqp-env.txt"


class RawDrive:
    """A synchronised KITTI raw drive `ROOT/<date>/<date>_drive_<id>_sync`, frame by frame.

    Calibration comes from `ROOT/<date>/calib_*.txt`; optional `semantic/` label images and
    `velodyne_labels/` per-point classes become `Frame.labels` / `Frame.point_labels`. `provenance` is
    "simulated" for a drive written by `cqp-env synth` (it holds SIMULATED_MARKER), else "real".
    `Frame.timestamp` is the camera time in seconds since midnight of the recording date; `meta["pose"]`
    the IMU's 4×4 pose from OXTS (KITTI devkit's Mercator projection), translated so that frame 0 is at 0.

    >>> drive = RawDrive("data/2011_09_26/2011_09_26_drive_0093_sync")   # doctest: +SKIP
    >>> frame = drive.frame(0); frame.points.shape                      # doctest: +SKIP
    (121015, 4)
    """

    def __init__(self, path):
        self.path = Path(path)
        match = DRIVE_NAME.match(self.path.name)
        if not match:
            raise KittiFormatError(f"{self.path}: a KITTI raw drive folder is named <date>_drive_<id>_sync")
        if not self.path.is_dir():
            raise KittiFormatError(f"{self.path}: drive folder is missing")
        self.date, self.drive = match["date"], match["drive"]
        try:
            self._day = datetime.strptime(self.date, "%Y_%m_%d")
        except ValueError:
            raise KittiFormatError(f"{self.path}: {self.date!r} is not a recording date") from None
        self.calibration = read_raw_calibration(self.path.parent)
        self.timestamps = read_timestamps(self.path / "image_02" / "timestamps.txt", self._day)
        self.velodyne_timestamps = read_timestamps(self.path / "velodyne_points" / "timestamps.txt", self._day)
        if len(self.velodyne_timestamps) != len(self.timestamps):
            raise KittiFormatError(
                f"{self.path / 'velodyne_points' / 'timestamps.txt'}: {len(self.velodyne_timestamps)} scans, "
                f"but image_02/timestamps.txt lists {len(self.timestamps)} images")
        for folder, suffix in (("image_02", ".png"), ("velodyne_points", ".bin")):
            data = self.path / folder / "data"
            present = set(os.listdir(data)) if data.is_dir() else set()
            missing = next((i for i in range(len(self)) if f"{i:010d}{suffix}" not in present), None)
            if missing is not None:
                raise KittiFormatError(f"{self.file(folder, missing, suffix)}: file is missing "
                                       f"(frame {missing} of the {len(self)} in {folder}/timestamps.txt)")

    has_scans = True

    @property
    def provenance(self) -> str:
        """"simulated" for a drive `cqp-env synth` wrote (SIMULATED_MARKER in its folder), else "real"."""
        return "simulated" if (self.path / SIMULATED_MARKER).is_file() else "real"

    @property
    def name(self) -> str:
        """The drive folder's name, `<date>_drive_<id>_sync`."""
        return self.path.name

    @property
    def identity(self) -> str:
        """Stable description of this drive for cache keys: layout, resolved path and frame count."""
        return f"kitti-raw:{self.path.resolve()}#frames={len(self)}"

    def __len__(self) -> int:
        return len(self.timestamps)

    def __iter__(self):
        return (self.frame(i) for i in range(len(self)))

    def file(self, folder: str, index: int, suffix: str) -> Path:
        """Path of frame `index` in a data folder such as `image_02` (KITTI's %010d numbering)."""
        return self.path / folder / "data" / f"{index:010d}{suffix}"

    def pixel_labels(self, index: int, shape):
        """The `semantic/` label image of frame `index` (H×W uint8, 255 = none), or None when it has none."""
        path = self.file("semantic", index, ".png")
        return read_label_image(path, shape) if path.exists() else None

    @cached_property
    def _oxts_origin(self):
        """Mercator scale and position of the first OXTS packet, the origin of every frame's pose."""
        first = read_oxts(self.file("oxts", 0, ".txt"))
        scale = float(np.cos(np.radians(first[0])))
        return scale, oxts_pose(first, scale)[:3, 3]

    def frame(self, index: int) -> Frame:
        """Read frame `index`: image, scan, calibration and, when present, ground truth and OXTS pose."""
        if not 0 <= index < len(self):
            raise IndexError(f"{self.path}: frame {index} out of range 0..{len(self) - 1}")
        image = read_image(self.file("image_02", index, ".png"))
        points = read_velodyne(self.file("velodyne_points", index, ".bin"))
        labels = self.pixel_labels(index, image.shape[:2])
        point_labels_path = self.file("velodyne_labels", index, ".bin")
        point_labels = read_point_labels(point_labels_path, len(points)) if point_labels_path.exists() else None
        meta = {"source": "kitti_raw", "provenance": self.provenance, "date": self.date, "velodyne_timestamp": float(self.velodyne_timestamps[index])}
        oxts_path = self.file("oxts", index, ".txt")
        if oxts_path.exists():
            packet = read_oxts(oxts_path)
            meta["oxts"] = dict(zip(OXTS_FIELDS, packet.tolist()))
            scale, origin = self._oxts_origin
            meta["pose"] = oxts_pose(packet, scale)
            meta["pose"][:3, 3] -= origin
        return Frame(image=image, points=points, calib=self.calibration, drive=self.drive, index=index,
                     timestamp=float(self.timestamps[index]), labels=labels, point_labels=point_labels, meta=meta)
