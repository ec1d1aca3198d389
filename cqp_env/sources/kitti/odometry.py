"""The KITTI odometry / SemanticKITTI sequence layout `ROOT/sequences/SS/`, read frame by frame into `Frame`s.

`calib.txt` (P0..P3 and Tr, Velodyne → camera 0; the images are rectified, so R0_rect is the identity),
`image_2/FFFFFF.png`, `velodyne/FFFFFF.bin`, optional `labels/FFFFFF.label` (SemanticKITTI: uint32 per point,
semantic id in the low 16 bits, instance in the high 16) and optional `times.txt`. Frame numbers may be sparse.
Dense pixel labels may be joined from a labelled-image folder (`LabelledImages`) by the name `SS_FFFFFF`.
"""
from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from cqp_env.classes import BUILDING, GROUND, PEDESTRIAN, UNKNOWN, UNLABELLED, VEGETATION, VEHICLE
from cqp_env.sources.frame import Calibration, Frame
from cqp_env.sources.kitti.calibration import read_calib_file
from cqp_env.sources.kitti.files import KittiFormatError, files_digest, read_bytes, read_image, read_text, read_velodyne
from cqp_env.sources.kitti.labelled import LabelledImages

ODOMETRY_CALIB_KEYS = {"P0": 12, "P1": 12, "P2": 12, "P3": 12, "Tr": 12}
FRAME_RATE = 10.0  # Hz: a frame's time when the sequence has no times.txt
# SemanticKITTI semantic id -> class id (README of ../shared/data; ids 0, 1 and any not listed: unlabelled)
SEMANTIC_KITTI_CLASSES = {
    **dict.fromkeys((10, 13, 16, 18, 20, 252, 256, 257, 258, 259), VEHICLE),
    **dict.fromkeys((11, 15, 30, 31, 32, 253, 254, 255), PEDESTRIAN),
    **dict.fromkeys((40, 44, 48, 49, 60), GROUND),
    **dict.fromkeys((70, 71, 72), VEGETATION),
    **dict.fromkeys((50, 51, 52), BUILDING),
    **dict.fromkeys((80, 81, 99), UNKNOWN),
    **dict.fromkeys((0, 1), UNLABELLED),
}
_LOOKUP = np.full(1 << 16, -1, np.int16)
_LOOKUP[list(SEMANTIC_KITTI_CLASSES)] = list(SEMANTIC_KITTI_CLASSES.values())


def read_odometry_calibration(path) -> Calibration:
    """Camera-2 calibration of an odometry sequence's `calib.txt`: P2 and Tr, with R0_rect the identity."""
    values = read_calib_file(path, ODOMETRY_CALIB_KEYS, ("P2", "Tr"))
    return Calibration(P2=values["P2"].reshape(3, 4), R0_rect=np.eye(3), Tr_velo_to_cam=values["Tr"].reshape(3, 4))


def read_semantic_labels(path, n_points: int) -> np.ndarray:
    """A SemanticKITTI `.label` file as one class id per point (uint8, 255 = unlabelled)."""
    data = read_bytes(Path(path))
    if len(data) != 4 * n_points:
        raise KittiFormatError(f"{path}: holds {len(data)} bytes, the scan's {n_points} points need {4 * n_points} "
                               "(one uint32 per point)")
    semantic = np.frombuffer(data, dtype="<u4") & 0xFFFF
    classes = _LOOKUP[semantic]
    if (classes < 0).any():
        raise KittiFormatError(f"{path}: semantic id {int(semantic[classes < 0][0])} (low 16 bits) is not a "
                               "SemanticKITTI class")
    return classes.astype(np.uint8)


def read_times(path) -> np.ndarray:
    """An odometry `times.txt`: seconds since the sequence's start, one line per frame."""
    path = Path(path)
    try:
        return np.array([float(line) for line in read_text(path).split()], dtype=np.float64)
    except ValueError:
        raise KittiFormatError(f"{path}: times must be numbers, one per line") from None


class OdometrySequence:
    """A KITTI odometry / SemanticKITTI sequence `ROOT/sequences/SS`, frame by frame.

    Frames are the `image_2/%06d.png` present, in number order (numbers may be sparse); `Frame.index` is the
    number, `Frame.drive` the sequence SS. With `velodyne/` every frame needs its scan; without it the frames
    are scanless. `labels/%06d.label` become `Frame.point_labels`; `pixel_labels`, a labelled-image folder,
    gives `Frame.labels` for the frames it holds as `SS_FFFFFF.png`.

    >>> sequence = OdometrySequence("semantickitti/sequences/08", pixel_labels="kitti_unizg/test")  # doctest: +SKIP
    >>> sequence.numbers, sequence.frame(0).point_labels.shape                                       # doctest: +SKIP
    ([720, 1500], (126715,))
    """

    provenance = "real"

    def __init__(self, path, pixel_labels=None):
        self.path = Path(path)
        if not self.path.is_dir():
            raise KittiFormatError(f"{self.path}: sequence folder is missing")
        self.name = self.path.name
        self.calibration = read_odometry_calibration(self.path / "calib.txt")
        images = sorted(p.stem for p in (self.path / "image_2").glob("*.png"))
        bad = [n for n in images if not re.fullmatch(r"\d{6}", n)]
        if bad:
            raise KittiFormatError(f"{self.path / 'image_2' / (bad[0] + '.png')}: odometry images are named %06d.png")
        if not images:
            raise KittiFormatError(f"{self.path}: the sequence holds no frames (no %06d.png images in image_2/)")
        self.numbers = [int(n) for n in images]
        self.has_scans = (self.path / "velodyne").is_dir()
        if self.has_scans:
            missing = next((n for n in self.numbers if not self.file("velodyne", n, ".bin").is_file()), None)
            if missing is not None:
                raise KittiFormatError(f"{self.file('velodyne', missing, '.bin')}: file is missing "
                                       f"(frame {missing} has an image in image_2/)")
        times = self.path / "times.txt"
        self.times = read_times(times) if times.is_file() else None
        if self.times is not None and self.numbers[-1] >= len(self.times):
            raise KittiFormatError(f"{times}: lists {len(self.times)} times, frame {self.numbers[-1]} needs one")
        self.pixel_label_folder = None if pixel_labels is None else LabelledImages(pixel_labels)

    @property
    def identity(self) -> str:
        """Layout, resolved path, frame numbers, a digest of the calibration and point labels, and the pixel labels'
        identity, for cache keys."""
        files = [self.path / "calib.txt"] + [path for n in self.numbers
                                             if (path := self.file("labels", n, ".label")).is_file()]
        text = (f"kitti-odometry:{self.path.resolve()}#frames={len(self)}:{self.numbers[0]}-{self.numbers[-1]}"
                f"#labels={files_digest(files)}")
        return text if self.pixel_label_folder is None else f"{text}#pixel_labels={self.pixel_label_folder.identity}"

    def __len__(self) -> int:
        return len(self.numbers)

    def __iter__(self):
        return (self.frame(i) for i in range(len(self)))

    def file(self, folder: str, number: int, suffix: str) -> Path:
        """Path of frame number `number` in `folder` (image_2, velodyne or labels)."""
        return self.path / folder / f"{number:06d}{suffix}"

    def pixel_label_name(self, index: int) -> str:
        """The name `SS_FFFFFF` under which a labelled-image folder holds the frame at `index`."""
        return f"{self.name}_{self.numbers[index]:06d}"

    def pixel_labels(self, index: int, shape):
        """The joined pixel labels of the frame at `index` (H×W uint8), or None when it has none."""
        folder, name = self.pixel_label_folder, self.pixel_label_name(index)
        if folder is None or name not in folder.names:
            return None
        return folder.labels(name, shape)

    def frame(self, index: int) -> Frame:
        """Read the frame at `index`: image, scan, calibration and, when present, point and pixel labels."""
        if not 0 <= index < len(self):
            raise IndexError(f"{self.path}: frame {index} out of range 0..{len(self) - 1}")
        number = self.numbers[index]
        image = read_image(self.file("image_2", number, ".png"))
        points = read_velodyne(self.file("velodyne", number, ".bin")) if self.has_scans else np.zeros((0, 4), np.float32)
        labels_path = self.file("labels", number, ".label")
        point_labels = read_semantic_labels(labels_path, len(points)) if self.has_scans and labels_path.is_file() else None
        timestamp = float(self.times[number]) if self.times is not None else number / FRAME_RATE
        labels = self.pixel_labels(index, image.shape[:2])
        return Frame(image=image, points=points, calib=self.calibration, drive=self.name, index=number,
                     timestamp=timestamp, labels=labels, point_labels=point_labels,
                     meta={"source": "kitti_odometry", "provenance": self.provenance,
                           "pixel_labels": None if labels is None else self.pixel_label_name(index)})
