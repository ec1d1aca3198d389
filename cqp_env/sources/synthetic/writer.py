"""Write a simulated drive in the KITTI raw layout, so that `RawDrive` reads simulated and real drives alike.

Layout under DIR: `<SYNTHETIC_DATE>/calib_{cam_to_cam,velo_to_cam,imu_to_velo}.txt` and
`<SYNTHETIC_DATE>/<SYNTHETIC_DATE>_drive_<id>_sync/` with `image_02`, `velodyne_points`, `oxts`
(data + timestamps.txt) plus the ground truth `semantic/data/%010d.png` and `velodyne_labels/data/%010d.bin`, and
the marker file `SIMULATED_MARKER` by which the reader tells a simulated drive from a real one.
Every file is written atomically; frames whose files all exist and are listed in the timestamps are skipped,
so an interrupted run resumes, and the same drive and seed give the same bytes, with any number of workers
(frames are simulated in a pool of processes and written in order by the parent).
"""
from __future__ import annotations

import math
import multiprocessing
import pickle
from collections import deque
from concurrent.futures import ProcessPoolExecutor
from contextlib import closing
from datetime import datetime, timedelta
from itertools import islice
from pathlib import Path

import cv2
import numpy as np
from threadpoolctl import threadpool_limits
from tqdm import tqdm

from cqp_env.sources.frame import Calibration
from cqp_env.sources.kitti import EARTH_RADIUS, OXTS_FIELDS, SIMULATED_MARKER, KittiFormatError, mercator, read_oxts
from cqp_env.sources.synthetic import SyntheticDrive
from cqp_env.storage import write_bytes_atomic
from cqp_env.workers import ignore_interrupts

SYNTHETIC_DATE = "2000_01_01"  # recording "day" of every simulated drive; timestamps count from its midnight
CALIB_TIME = "01-Jan-2000 00:00:00"
GEO_ORIGIN = (49.011, 8.4165, 110.0)  # lat, lon (degrees), alt (m) of the world origin: Karlsruhe, as KITTI
DEFAULT_RESOLUTION = 0.17
PNG_OPTIONS = [cv2.IMWRITE_PNG_COMPRESSION, 3]
PNG_END = b"IEND\xaeB`\x82"  # the IEND chunk that closes every complete PNG
TIMESTAMP_FOLDERS = ("image_02", "velodyne_points", "oxts")
CALIBRATION_FILES = ("calib_cam_to_cam.txt", "calib_velo_to_cam.txt", "calib_imu_to_velo.txt")


def drive_id(profile: str, seed: int, start: int = 0, resolution: float = DEFAULT_RESOLUTION) -> str:
    """Drive id of a simulated drive: `<profile>-s<seed>`, plus `-r<deg>` / `-f<start>` when not default."""
    name = f"{profile}-s{seed}"
    if resolution != DEFAULT_RESOLUTION:
        name += f"-r{resolution:g}"
    if start:
        name += f"-f{start}"
    return name


def _number(value: float) -> str:
    """KITTI's `%e` style (7.215377e+02) with as many digits as the float needs to read back exactly."""
    return np.format_float_scientific(float(value), unique=True, min_digits=6, exp_digits=2)


def _calib_text(entries) -> bytes:
    lines = [f"{key}: {value}" if isinstance(value, str) else f"{key}: {' '.join(map(_number, np.ravel(value)))}"
             for key, value in entries]
    return ("\n".join(lines) + "\n").encode()


def calibration_files(calib: Calibration, image_size) -> dict:
    """The three KITTI raw calibration files (name -> bytes) of a rig with one ideal camera 2.

    Camera 00 is the rectified reference (same intrinsics, no offset); cameras 01/03 do not exist.
    Images are rectified already, so distortion is zero and S = S_rect = the image size (W, H).
    """
    height, width = image_size
    k = calib.P2[:, :3]
    offset = np.linalg.solve(k, calib.P2[:, 3])
    size = np.array([width, height], dtype=float)
    cameras = []
    for cam, p_rect, t in (("00", np.hstack([k, np.zeros((3, 1))]), np.zeros(3)), ("02", calib.P2, offset)):
        cameras += [(f"S_{cam}", size), (f"K_{cam}", k), (f"D_{cam}", np.zeros(5)), (f"R_{cam}", np.eye(3)),
                    (f"T_{cam}", t), (f"S_rect_{cam}", size), (f"R_rect_{cam}", calib.R0_rect),
                    (f"P_rect_{cam}", p_rect)]
    return {
        "calib_cam_to_cam.txt": _calib_text([("calib_time", CALIB_TIME), ("corner_dist", 0.0)] + cameras),
        "calib_velo_to_cam.txt": _calib_text([
            ("calib_time", CALIB_TIME), ("R", calib.Tr_velo_to_cam[:, :3]), ("T", calib.Tr_velo_to_cam[:, 3]),
            ("delta_f", np.zeros(2)), ("delta_c", np.zeros(2))]),
        # the OXTS poses written are the Velodyne's, so the IMU sits at the Velodyne
        "calib_imu_to_velo.txt": _calib_text([("calib_time", CALIB_TIME), ("R", np.eye(3)), ("T", np.zeros(3))]),
    }


def rotation_to_rpy(rotation: np.ndarray):
    """(roll, pitch, yaw) with rotation = Rz(yaw)·Ry(pitch)·Rx(roll), KITTI's OXTS convention."""
    yaw = math.atan2(rotation[1, 0], rotation[0, 0])
    pitch = math.atan2(-rotation[2, 0], math.hypot(rotation[0, 0], rotation[1, 0]))
    roll = math.atan2(rotation[2, 1], rotation[2, 2])
    return roll, pitch, yaw


def _inverse_mercator(x, y, scale):
    lon = math.degrees(x / (scale * EARTH_RADIUS))
    lat = 2.0 * math.degrees(math.atan(math.exp(y / (scale * EARTH_RADIUS)))) - 90.0
    return lat, lon


def geo_position(pose: np.ndarray, scale: float):
    """(lat, lon, alt) of a world pose (x east, y north, z up, metres from `GEO_ORIGIN`) at Mercator `scale`."""
    origin_x, origin_y = mercator(GEO_ORIGIN[0], GEO_ORIGIN[1], scale)
    lat, lon = _inverse_mercator(origin_x + pose[0, 3], origin_y + pose[1, 3], scale)
    return lat, lon, GEO_ORIGIN[2] + pose[2, 3]


def mercator_scale(first_pose: np.ndarray) -> float:
    """The Mercator scale cos(lat₀) of KITTI's devkit, with lat₀ the first frame's own latitude (fixed point)."""
    scale = math.cos(math.radians(GEO_ORIGIN[0]))
    for _ in range(8):  # the latitude depends on the scale only through metres-per-degree: converges at once
        scale = math.cos(math.radians(geo_position(first_pose, scale)[0]))
    return scale


def oxts_text(pose: np.ndarray, scale: float) -> bytes:
    """One OXTS packet for a 4×4 world pose: lat, lon, alt, roll, pitch, yaw; the other 24 fields are 0."""
    values = [*geo_position(pose, scale), *rotation_to_rpy(pose[:3, :3])]
    fields = [repr(float(v)) for v in values] + ["0"] * (len(OXTS_FIELDS) - len(values))
    return (" ".join(fields) + "\n").encode()


def timestamp_text(seconds: float) -> str:
    """KITTI timestamp line `YYYY-MM-DD HH:MM:SS.nnnnnnnnn` for `seconds` after midnight of SYNTHETIC_DATE."""
    if not math.isfinite(seconds) or seconds < 0:
        raise ValueError(f"Frame.timestamp must be finite and ≥ 0 seconds, got {seconds}")
    nanoseconds = round(seconds * 1e9)
    whole = datetime.strptime(SYNTHETIC_DATE, "%Y_%m_%d") + timedelta(seconds=nanoseconds // 10**9)
    return f"{whole:%Y-%m-%d %H:%M:%S}.{nanoseconds % 10**9:09d}"


def _existing_stamps(drive_dir: Path) -> list[str]:
    """Timestamp lines common to the three timestamps files: the frames a previous run completed, in order."""
    lists = []
    for folder in TIMESTAMP_FOLDERS:
        path = drive_dir / folder / "timestamps.txt"
        lists.append(path.read_text().splitlines() if path.exists() else [])
    common = 0
    while common < min(map(len, lists)) and len({lines[common] for lines in lists}) == 1:
        common += 1
    return lists[0][:common]


_WORKER = {}  # the drive a pool worker simulates, set by `_start_worker`


def _start_worker(drive):
    """Pool initializer: one thread per worker for BLAS, OpenMP and OpenCV, so workers do not oversubscribe cores."""
    ignore_interrupts()

    cv2.setNumThreads(1)
    threadpool_limits(limits=1)
    _WORKER["drive"] = drive


def _simulate(index: int):
    return _WORKER["drive"].frame(index)


def simulated_frames(drive, indices, workers: int = 1):
    """Yield `drive.frame(i)` for `indices`, in order, computed in `workers` spawned processes when > 1.

    The drive is pickled once to each worker; at most 2·workers frames are in flight, so memory stays bounded.
    """
    if workers == 1:
        yield from map(drive.frame, indices)
        return
    try:
        pickle.dumps(drive)
    except (pickle.PicklingError, AttributeError, TypeError) as error:
        raise ValueError(f"workers={workers}: the drive {drive!r} cannot be sent to worker processes ({error}); "
                         "use workers=1") from error
    pool = ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn"),
                               initializer=_start_worker, initargs=(drive,))
    try:
        todo = iter(indices)
        pending = deque(pool.submit(_simulate, index) for index in islice(todo, 2 * workers))
        while pending:
            frame = pending.popleft().result()
            pending.extend(pool.submit(_simulate, index) for index in islice(todo, 1))
            yield frame
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


class RawDriveWriter:
    """Writes frames of a drive (`.calibration`, `.frame(i)` with labels, point labels and meta["pose"])
    as KITTI raw drive `<out>/<SYNTHETIC_DATE>/<SYNTHETIC_DATE>_drive_<drive_id>_sync`."""

    def __init__(self, drive, out, drive_id: str):
        self.drive = drive
        self.date_dir = Path(out) / SYNTHETIC_DATE
        self.path = self.date_dir / f"{SYNTHETIC_DATE}_drive_{drive_id}_sync"
        self._scale = None

    def files(self, index: int) -> dict:
        """The data files of written frame `index` (key -> path)."""
        name = f"{index:010d}"
        return {"image": self.path / "image_02" / "data" / f"{name}.png",
                "points": self.path / "velodyne_points" / "data" / f"{name}.bin",
                "oxts": self.path / "oxts" / "data" / f"{name}.txt",
                "labels": self.path / "semantic" / "data" / f"{name}.png",
                "point_labels": self.path / "velodyne_labels" / "data" / f"{name}.bin"}

    def complete(self, index: int) -> bool:
        """Whether written frame `index` has all its files, whole: PNGs end in IEND, sizes agree, OXTS parses."""
        files = self.files(index)
        if not all(path.is_file() for path in files.values()):
            return False
        n_bytes = files["points"].stat().st_size
        if n_bytes == 0 or n_bytes % 16 or files["point_labels"].stat().st_size != n_bytes // 16:
            return False
        for name in ("image", "labels"):
            with open(files[name], "rb") as handle:
                handle.seek(max(0, files[name].stat().st_size - len(PNG_END)))
                if handle.read() != PNG_END:
                    return False
        try:
            read_oxts(files["oxts"])
        except KittiFormatError:
            return False
        return True

    def _ensure_calibration(self, image_size):
        for name, data in calibration_files(self.drive.calibration, image_size).items():
            path = self.date_dir / name
            if not path.exists():
                write_bytes_atomic(path, data)
            elif path.read_bytes() != data:
                raise ValueError(f"{path}: holds a different calibration than this drive's; "
                                 "write this drive to another output folder")

    def _scale_for(self, index: int, pose: np.ndarray) -> float:
        """Mercator scale of the drive, fixed by its frame 0 (from its pose, or its written OXTS packet)."""
        if self._scale is None:
            if index == 0:
                self._scale = mercator_scale(pose)
            else:
                self._scale = math.cos(math.radians(read_oxts(self.files(0)["oxts"])[0]))
        return self._scale

    def write_frame(self, index: int, frame) -> str:
        """Write one frame's five data files; returns its timestamp line."""
        for name in ("labels", "point_labels"):
            if getattr(frame, name) is None:
                raise ValueError(f"frame {frame.index} of drive {frame.drive!r} has no {name}: "
                                 "a simulated drive must carry its ground truth")
        if "pose" not in frame.meta:
            raise ValueError(f"frame {frame.index} of drive {frame.drive!r} has no meta['pose']")
        pose = np.asarray(frame.meta["pose"], dtype=np.float64)
        files = self.files(index)
        ok_labels, labels_png = cv2.imencode(".png", frame.labels, PNG_OPTIONS)
        ok_image, image_png = cv2.imencode(".png", cv2.cvtColor(frame.image, cv2.COLOR_RGB2BGR), PNG_OPTIONS)
        if not (ok_labels and ok_image):
            raise ValueError(f"frame {frame.index}: PNG encoding failed")
        write_bytes_atomic(files["labels"], labels_png.tobytes())
        write_bytes_atomic(files["point_labels"], np.ascontiguousarray(frame.point_labels, dtype=np.uint8).tobytes())
        write_bytes_atomic(files["oxts"], oxts_text(pose, self._scale_for(index, pose)))
        write_bytes_atomic(files["points"], np.ascontiguousarray(frame.points, dtype="<f4").tobytes())
        write_bytes_atomic(files["image"], image_png.tobytes())
        return timestamp_text(float(frame.timestamp))

    def _write_stamps(self, stamps):
        data = ("\n".join(stamps) + "\n").encode()
        for folder in TIMESTAMP_FOLDERS:
            write_bytes_atomic(self.path / folder / "timestamps.txt", data)

    def write(self, frames: int, start: int = 0, progress: bool = True, workers: int = 1) -> Path:
        """Write drive frames start..start+frames-1 as files 0..frames-1, skipping completed ones.

        With `workers` > 1 the frames are simulated in that many processes (the drive must pickle).
        """
        if frames < 1 or start < 0:
            raise ValueError(f"frames must be ≥ 1 and start ≥ 0, got frames={frames}, start={start}")
        if isinstance(workers, bool) or not isinstance(workers, (int, np.integer)) or workers < 1:
            raise ValueError(f"workers must be an integer ≥ 1, got {workers!r}")
        marker = self.path / SIMULATED_MARKER
        if not marker.is_file():
            write_bytes_atomic(marker, b"frames simulated by cqp-env (cqp_env.sources.synthetic), not recorded\n")
        stamps = _existing_stamps(self.path)
        todo = [k for k in range(frames) if k >= len(stamps) or not self.complete(k)]
        calibrated = False
        simulated = simulated_frames(self.drive, [start + k for k in todo], max(1, min(int(workers), len(todo))))
        with closing(simulated), tqdm(total=frames, initial=frames - len(todo), unit="frame", desc=self.path.name,
                                      disable=not progress, dynamic_ncols=True) as bar:
            for k, frame in zip(todo, simulated):
                if not calibrated:
                    self._ensure_calibration(frame.image.shape[:2])
                    calibrated = True
                stamp = self.write_frame(k, frame)
                if k == len(stamps):  # frames are written in order: the timestamps mark them complete
                    stamps.append(stamp)
                    self._write_stamps(stamps)
                bar.update()
        if not calibrated:  # nothing left to simulate: repair what an interruption may have left
            if not all((self.date_dir / name).exists() for name in CALIBRATION_FILES):
                self._ensure_calibration(self.drive.frame(start).image.shape[:2])
            self._write_stamps(stamps)
        return self.path


def write_synthetic_drive(profile, out, frames: int, seed: int = 0, start: int = 0,
                          resolution: float = DEFAULT_RESOLUTION, progress: bool = True, workers: int = 2) -> Path:
    """Simulate `frames` frames of `profile` (a name, a YAML path or a Profile; from frame `start`) and write them
    as a KITTI raw drive under `out`, named by the profile's name, in `workers` processes (each casting rays with
    one thread when there are several)."""
    drive = SyntheticDrive(profile, seed=seed, horizontal_resolution_deg=resolution, threads=1 if workers > 1 else 0)
    writer = RawDriveWriter(drive, out, drive_id(drive.profile.name, seed, start, resolution))
    return writer.write(frames, start, progress, workers)
