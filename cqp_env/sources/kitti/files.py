"""KITTI's per-frame files (Velodyne scans, images, label images, point labels), read strictly: a missing or
malformed file is a `KittiFormatError` naming it."""
from __future__ import annotations

import hashlib
from pathlib import Path

import cv2
import numpy as np


class KittiFormatError(ValueError):
    """A KITTI file is missing or malformed; the message names the file and the key or field."""


def read_text(path: Path) -> str:
    """A text file's contents; a missing or binary file is a KittiFormatError naming it."""
    try:
        return path.read_text()
    except FileNotFoundError:
        raise KittiFormatError(f"{path}: file is missing") from None
    except UnicodeDecodeError:
        raise KittiFormatError(f"{path}: not a text file") from None


def read_bytes(path: Path) -> bytes:
    """A file's bytes; a missing file is a KittiFormatError naming it."""
    try:
        return path.read_bytes()
    except FileNotFoundError:
        raise KittiFormatError(f"{path}: file is missing") from None


def files_digest(paths) -> str:
    """16-hex-digit digest of the names and bytes of some files: what a cache key holds of ground-truth files,
    so that a relabelled frame gives a new key."""
    digest = hashlib.sha256()
    for path in paths:
        digest.update(Path(path).name.encode() + b"\0" + read_bytes(Path(path)))
    return digest.hexdigest()[:16]


def read_velodyne(path) -> np.ndarray:
    """A Velodyne scan `.bin`: N×4 float32 (x, y, z, reflectance)."""
    data = read_bytes(Path(path))
    if len(data) % 16:
        raise KittiFormatError(f"{path}: size {len(data)} bytes is not a multiple of 16 (4 float32 per point)")
    points = np.frombuffer(data, dtype="<f4").reshape(-1, 4).copy()
    if not np.all(np.isfinite(points)):
        raise KittiFormatError(f"{path}: scan holds non-finite values")
    return points


def read_point_labels(path, n_points: int) -> np.ndarray:
    """A per-point class file `.bin`: one uint8 class id per Velodyne point."""
    labels = np.frombuffer(read_bytes(Path(path)), dtype=np.uint8).copy()
    if labels.size != n_points:
        raise KittiFormatError(f"{path}: holds {labels.size} point labels, the scan has {n_points} points")
    return labels


def read_image(path) -> np.ndarray:
    """A colour PNG as H×W×3 uint8 RGB."""
    return cv2.cvtColor(decode_png(path, cv2.IMREAD_COLOR), cv2.COLOR_BGR2RGB)


def decode_png(path, flags=cv2.IMREAD_UNCHANGED, what: str = "a readable image") -> np.ndarray:
    """A PNG decoded by OpenCV as it is stored (channels in BGR(A) order); an unreadable one is a KittiFormatError
    saying it is not `what`."""
    image = cv2.imdecode(np.frombuffer(read_bytes(Path(path)), np.uint8), flags)
    if image is None:
        raise KittiFormatError(f"{path}: not {what}")
    return image


def read_label_image(path, shape) -> np.ndarray:
    """A single-channel uint8 PNG of class ids (255 = unlabelled) of the given H×W shape."""
    labels = decode_png(path, what="a single-channel 8-bit label image")
    if labels.dtype != np.uint8 or labels.ndim != 2:
        raise KittiFormatError(f"{path}: not a single-channel 8-bit label image")
    if labels.shape != tuple(shape):
        raise KittiFormatError(f"{path}: label image is {labels.shape}, the camera image is {tuple(shape)}")
    return labels
