"""KITTI calibration files (`key: values` text) of raw recording days and object frames, as `Calibration`s."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from cqp_env.sources.frame import Calibration
from cqp_env.sources.kitti.files import KittiFormatError, read_text


def _camera_keys(prefixes_counts):
    return {f"{prefix}_{cam:02d}": count for prefix, count in prefixes_counts for cam in range(4)}


# key -> number of values (None = free text) of each KITTI calibration file
CAM_TO_CAM_KEYS = {"calib_time": None, "corner_dist": 1, **_camera_keys(
    (("S", 2), ("K", 9), ("D", 5), ("R", 9), ("T", 3), ("S_rect", 2), ("R_rect", 9), ("P_rect", 12)))}
VELO_TO_CAM_KEYS = {"calib_time": None, "R": 9, "T": 3, "delta_f": 2, "delta_c": 2}
IMU_TO_VELO_KEYS = {"calib_time": None, "R": 9, "T": 3}
OBJECT_CALIB_KEYS = {"P0": 12, "P1": 12, "P2": 12, "P3": 12, "R0_rect": 9, "Tr_velo_to_cam": 12,
                     "Tr_imu_to_velo": 12}


def read_calib_file(path, known: dict, required=()) -> dict:
    """Parse a `key: values` KITTI calibration file, accepting exactly the keys of `known`.

    Returns key -> float64 array (or str for free-text keys such as `calib_time`).
    """
    path = Path(path)
    text = read_text(path)
    values = {}
    for number, line in enumerate(text.splitlines(), 1):
        if not line.strip():
            continue
        key, sep, rest = line.partition(":")
        key = key.strip()
        if not sep:
            raise KittiFormatError(f"{path}:{number}: expected 'key: values', got {line[:60]!r}")
        if key not in known:
            raise KittiFormatError(f"{path}:{number}: unknown calibration key {key!r}")
        if key in values:
            raise KittiFormatError(f"{path}:{number}: calibration key {key!r} appears twice")
        count = known[key]
        if count is None:
            values[key] = rest.strip()
            continue
        try:
            numbers = np.array(rest.split(), dtype=np.float64)
        except ValueError:
            raise KittiFormatError(f"{path}:{number}: key {key!r} has a non-numeric value") from None
        if numbers.size != count:
            raise KittiFormatError(
                f"{path}:{number}: key {key!r} needs {count} values, got {numbers.size}")
        if not np.all(np.isfinite(numbers)):
            raise KittiFormatError(f"{path}:{number}: key {key!r} has a non-finite value")
        values[key] = numbers
    for key in required:
        if key not in values:
            raise KittiFormatError(f"{path}: missing calibration key {key!r}")
    return values


def read_raw_calibration(date_dir) -> Calibration:
    """Camera-2 calibration of a raw recording day from `calib_cam_to_cam.txt` and `calib_velo_to_cam.txt`."""
    date_dir = Path(date_dir)
    cam = read_calib_file(date_dir / "calib_cam_to_cam.txt", CAM_TO_CAM_KEYS, ("P_rect_02", "R_rect_00"))
    velo = read_calib_file(date_dir / "calib_velo_to_cam.txt", VELO_TO_CAM_KEYS, ("R", "T"))
    return Calibration(
        P2=cam["P_rect_02"].reshape(3, 4),
        R0_rect=cam["R_rect_00"].reshape(3, 3),
        Tr_velo_to_cam=np.hstack([velo["R"].reshape(3, 3), velo["T"].reshape(3, 1)]),
    )


def read_object_calibration(path) -> Calibration:
    """Camera-2 calibration of one KITTI object-benchmark frame (`calib/%06d.txt`)."""
    values = read_calib_file(path, OBJECT_CALIB_KEYS, ("P2", "R0_rect", "Tr_velo_to_cam"))
    return Calibration(P2=values["P2"].reshape(3, 4), R0_rect=values["R0_rect"].reshape(3, 3),
                       Tr_velo_to_cam=values["Tr_velo_to_cam"].reshape(3, 4))
