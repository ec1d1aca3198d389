"""KITTI's OXTS (GPS/IMU) packets and the IMU pose of the devkit's Mercator projection."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from cqp_env.sources.kitti.files import KittiFormatError, read_text

OXTS_FIELDS = ("lat", "lon", "alt", "roll", "pitch", "yaw", "vn", "ve", "vf", "vl", "vu", "ax", "ay", "az",
               "af", "al", "au", "wx", "wy", "wz", "wf", "wl", "wu", "pos_accuracy", "vel_accuracy",
               "navstat", "numsats", "posmode", "velmode", "orimode")
EARTH_RADIUS = 6378137.0  # metres, as in KITTI's devkit (convertOxtsToPose)


def read_oxts(path) -> np.ndarray:
    """One OXTS packet (`oxts/data/%010d.txt`): the 30 values of `OXTS_FIELDS`."""
    text = read_text(Path(path))
    try:
        values = np.array(text.split(), dtype=np.float64)
    except ValueError:
        raise KittiFormatError(f"{path}: OXTS packet has a non-numeric value") from None
    if values.size != len(OXTS_FIELDS):
        raise KittiFormatError(f"{path}: OXTS packet needs {len(OXTS_FIELDS)} values, got {values.size}")
    return values


def oxts_rotation(roll, pitch, yaw) -> np.ndarray:
    """KITTI's IMU orientation R = Rz(yaw)·Ry(pitch)·Rx(roll) (east-north-up world)."""
    cr, sr, cp, sp, cy, sy = np.cos(roll), np.sin(roll), np.cos(pitch), np.sin(pitch), np.cos(yaw), np.sin(yaw)
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return rz @ ry @ rx


def mercator(lat, lon, scale):
    """KITTI's Mercator projection (latToScale/latlonToMercator): metres east and north."""
    x = scale * EARTH_RADIUS * np.radians(lon)
    y = scale * EARTH_RADIUS * np.log(np.tan(np.radians(90.0 + lat) / 2.0))
    return x, y


def oxts_pose(packet, scale) -> np.ndarray:
    """4×4 pose of the IMU in the Mercator world of `scale` = cos(latitude of the drive's first packet)."""
    pose = np.eye(4)
    pose[:3, :3] = oxts_rotation(*packet[3:6])
    pose[0, 3], pose[1, 3] = mercator(packet[0], packet[1], scale)
    pose[2, 3] = packet[2]
    return pose
