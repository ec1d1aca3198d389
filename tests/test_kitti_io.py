"""KITTI readers (raw + object), the KITTI-raw writer of simulated drives, source specs and `cqp-env synth`."""
from __future__ import annotations

import re
import shutil
from pathlib import Path

import numpy as np
import pytest

from cqp_env.sources import KittiFormatError, ObjectDataset, ObjectLabel, RawDrive, open_source, read_raw_calibration
from cqp_env.sources.frame import Calibration, Frame
from cqp_env.sources.kitti import (CAM_TO_CAM_KEYS, OBJECT_CALIB_KEYS, oxts_rotation, read_calib_file,
                                   read_object_labels, read_velodyne)
from cqp_env.sources.spec import SourceSpecError
from cqp_env.cli import main
from cqp_env.sources.synthetic import SyntheticDrive
from cqp_env.sources.synthetic.writer import (SYNTHETIC_DATE, RawDriveWriter, calibration_files, drive_id,
                                             rotation_to_rpy, timestamp_text)

DATA = Path(__file__).resolve().parents[1] / ".." / "shared" / "data"
RAW_CALIB = DATA / "kitti_raw_calib" / "2011_09_26"
OBJECT = DATA / "kitti_object"
needs_data = pytest.mark.skipif(not DATA.is_dir(), reason=f"real KITTI sample data not found at {DATA}")

# KITTI raw 2011_09_26 camera-2 calibration, as printed in calib_cam_to_cam.txt / calib_velo_to_cam.txt
KITTI_CALIB = Calibration(
    P2=[[7.215377e+02, 0, 6.095593e+02, 4.485728e+01], [0, 7.215377e+02, 1.728540e+02, 2.163791e-01],
        [0, 0, 1, 2.745884e-03]],
    R0_rect=[[9.999239e-01, 9.837760e-03, -7.445048e-03], [-9.869795e-03, 9.999421e-01, -4.278459e-03],
             [7.402527e-03, 4.351614e-03, 9.999631e-01]],
    Tr_velo_to_cam=[[7.533745e-03, -9.999714e-01, -6.166020e-04, -4.069766e-03],
                    [1.480249e-02, 7.280733e-04, -9.998902e-01, -7.631618e-02],
                    [9.998621e-01, 7.523790e-03, 1.480755e-02, -2.717806e-01]])


class RecordedDrive:
    """A deterministic stand-in drive with the writer's interface; counts `frame` calls, can fail on one."""

    def __init__(self, n_points=(900, 1400), shape=(24, 40), fail_at=None):
        self.calibration, self.n_points, self.shape, self.fail_at, self.calls = KITTI_CALIB, n_points, shape, fail_at, []

    def frame(self, index):
        if index == self.fail_at:
            raise RuntimeError(f"interrupted at frame {index}")
        self.calls.append(index)
        rng = np.random.default_rng(index)
        n = int(rng.integers(*self.n_points))
        yaw, pitch, roll = 0.3 + 0.05 * index, 0.01 * np.sin(index), -0.02
        pose = np.eye(4)
        pose[:3, :3] = oxts_rotation(roll, pitch, yaw)
        pose[:3, 3] = [120.0 + 1.3 * index, -450.0 + 0.4 * index ** 2, 0.1 * index]
        return Frame(image=rng.integers(0, 256, (*self.shape, 3), dtype=np.uint8),
                     points=(rng.normal(size=(n, 4)) * 20).astype(np.float32), calib=self.calibration,
                     drive="recorded", index=index, timestamp=0.1 * index + 1e-9 * index,
                     labels=rng.choice([0, 1, 2, 3, 4, 5, 6, 255], size=self.shape).astype(np.uint8),
                     point_labels=rng.integers(0, 7, n, dtype=np.uint8), meta={"pose": pose})


class Replay:
    """Frames simulated beforehand, served with a drive's interface."""

    def __init__(self, calibration, frames):
        self.calibration, self.frames = calibration, frames

    def frame(self, index):
        return self.frames[index]


def tree_bytes(root: Path) -> dict:
    return {str(p.relative_to(root)): p.read_bytes() for p in sorted(root.rglob("*")) if p.is_file()}


# --- real KITTI files ---------------------------------------------------------------------------

@needs_data
def test_real_raw_calibration_parses_with_known_values():
    calib = read_raw_calibration(RAW_CALIB)
    assert calib.P2[0, 0] == 721.5377 and calib.P2[0, 3] == 44.85728 and calib.P2[2, 3] == 2.745884e-03
    assert calib.R0_rect[0, 1] == 9.837760e-03
    assert calib.Tr_velo_to_cam[1, 2] == -9.998902e-01 and calib.Tr_velo_to_cam[2, 3] == -2.717806e-01
    # the object benchmark's frame 000001 was recorded that day: its differently laid-out file agrees
    other = ObjectDataset(OBJECT).calibration(1)
    for name in ("P2", "R0_rect", "Tr_velo_to_cam"):
        np.testing.assert_array_equal(getattr(calib, name), getattr(other, name))
    cam = read_calib_file(RAW_CALIB / "calib_cam_to_cam.txt", CAM_TO_CAM_KEYS)
    assert cam["calib_time"] == "09-Jan-2012 13:57:47" and cam["S_rect_02"].tolist() == [1242.0, 375.0]


@needs_data
def test_real_object_frames_read_with_labels_and_boxes():
    data = ObjectDataset(OBJECT)
    assert len(data) == 3 and data.ids == [0, 1, 2]
    types = [[label.type for label in data.labels(i)] for i in range(3)]
    assert types == [["Pedestrian"], ["Truck", "Car", "Cyclist"] + ["DontCare"] * 4, ["Misc", "Car"]]
    for i in range(3):
        frame = data.frame(i)
        assert 115_000 <= len(frame.points) <= 127_000 and frame.points.dtype == np.float32
        assert frame.image.shape in ((375, 1242, 3), (370, 1224, 3)) and frame.index == i
        for label in data.labels(i):
            if label.type == "DontCare":
                continue
            # the 3D box projected into the image covers the labelled 2D box (an independent annotation)
            uv, depth = frame.calib.velo_to_image(label.corners(frame.calib))
            assert np.all(depth > 0)
            projected, annotated = np.r_[uv.min(0), uv.max(0)], np.asarray(label.bbox)
            overlap = np.prod(np.clip(np.minimum(projected[2:], annotated[2:]) -
                                      np.maximum(projected[:2], annotated[:2]), 0, None))
            area = lambda box: np.prod(box[2:] - box[:2])
            assert overlap / (area(projected) + area(annotated) - overlap) > 0.85, (i, label.type)
    pedestrian = data.labels(0)[0]
    frame = data.frame(0)
    inside = pedestrian.contains(frame.points, frame.calib)
    centre = frame.points[inside, :3].mean(0)
    assert inside.sum() >= 150 and 8.0 < centre[0] < 9.5 and -2.5 < centre[1] < 0  # ~8.4 m ahead, to the right


def test_box_corners_closed_form():
    # camera axes (x right, y down, z forward) from Velodyne axes (x forward, y left, z up), no rectification
    calib = Calibration(P2=np.hstack([np.eye(3), np.zeros((3, 1))]), R0_rect=np.eye(3),
                        Tr_velo_to_cam=[[0, -1, 0, 0], [0, 0, -1, 0], [1, 0, 0, 0]])
    label = ObjectLabel("Car", 0, 0, 0, (0, 0, 1, 1), dimensions=(2.0, 1.0, 4.0), location=(3.0, 1.0, 10.0),
                        rotation_y=np.pi / 2)  # heading along the camera's -z: length along the Velodyne x
    corners = label.corners(calib)
    np.testing.assert_allclose(corners.min(0), [8.0, -3.5, -1.0], atol=1e-12)
    np.testing.assert_allclose(corners.max(0), [12.0, -2.5, 1.0], atol=1e-12)
    points = np.array([[10, -3, 0, 0], [11.9, -2.6, 0.9, 0], [12.1, -3, 0, 0], [10, -3.6, 0, 0], [10, -3, 1.1, 0]])
    assert label.contains(points, calib).tolist() == [True, True, False, False, False]


@needs_data
def test_points_in_box_matches_open3d():
    o3d = pytest.importorskip("open3d")
    data = ObjectDataset(OBJECT)
    frame = data.frame(2)
    for label in data.labels(2):
        corners = label.corners(frame.calib)
        obb = o3d.geometry.OrientedBoundingBox.create_from_points(o3d.utility.Vector3dVector(corners))
        reference = np.zeros(len(frame.points), bool)
        reference[obb.get_point_indices_within_bounding_box(
            o3d.utility.Vector3dVector(frame.points[:, :3].astype(np.float64)))] = True
        mine = label.contains(frame.points, frame.calib)
        assert mine.sum() > 50
        assert (mine != reference).sum() <= 2  # only points on the faces may differ by rounding


def _haversine(lat1, lon1, lat2, lon2, radius=6378137.0):
    lat1, lon1, lat2, lon2 = map(np.radians, (lat1, lon1, lat2, lon2))
    h = np.sin((lat2 - lat1) / 2) ** 2 + np.cos(lat1) * np.cos(lat2) * np.sin((lon2 - lon1) / 2) ** 2
    return 2 * radius * np.arcsin(np.sqrt(h))


@needs_data
def test_raw_drive_from_real_kitti_files(tmp_path):
    """Real 2011-09-26 calibration files and two real frames of that day, laid out as a KITTI raw drive."""
    date_dir = tmp_path / "2011_09_26"
    shutil.copytree(RAW_CALIB, date_dir)
    path = date_dir / "2011_09_26_drive_0005_sync"
    packets = ["49.015003823272 8.4342971002335 116.43032836914 0.035752 0.00903 -2.6087069803847"
               + " 0" * 17 + " 0.64 0.04 4 10 4 4 0",
               "49.015081 8.434213 116.5 0.0357 0.0091 1.5707963267948966" + " 0" * 17 + " 0.64 0.04 4 10 4 4 0"]
    for k, kitti_id in enumerate((1, 2)):
        for folder, source, suffix in (("image_02", "image_2", ".png"), ("velodyne_points", "velodyne", ".bin")):
            (path / folder / "data").mkdir(parents=True, exist_ok=True)
            shutil.copy(OBJECT / "training" / source / f"{kitti_id:06d}{suffix}",
                        path / folder / "data" / f"{k:010d}{suffix}")
        (path / "oxts" / "data").mkdir(parents=True, exist_ok=True)
        (path / "oxts" / "data" / f"{k:010d}.txt").write_text(packets[k] + "\n")
    (path / "image_02" / "timestamps.txt").write_text("2011-09-26 13:02:25.964389445\n2011-09-26 13:02:26.068211361\n")
    (path / "velodyne_points" / "timestamps.txt").write_text(
        "2011-09-26 13:02:25.951199337\n2011-09-26 13:02:26.054938350\n")
    drive = open_source(path)
    assert isinstance(drive, RawDrive) and len(drive) == 2 and drive.drive == "0005" and drive.date == "2011_09_26"
    objects = ObjectDataset(OBJECT)
    frame = drive.frame(1)
    np.testing.assert_array_equal(frame.points, objects.frame(2).points)
    np.testing.assert_array_equal(frame.image, objects.frame(2).image)
    assert frame.labels is None and frame.point_labels is None
    assert frame.timestamp == pytest.approx(13 * 3600 + 2 * 60 + 26.068211361, abs=1e-7)
    assert frame.meta["velodyne_timestamp"] == pytest.approx(13 * 3600 + 2 * 60 + 26.054938350, abs=1e-7)
    assert frame.meta["oxts"]["numsats"] == 10 and frame.meta["oxts"]["yaw"] == np.pi / 2
    # devkit Mercator at the first packet's latitude is locally metric: it agrees with the great-circle distance
    (lat0, lon0), (lat1, lon1) = (map(float, p.split()[:2]) for p in packets)
    offset = frame.meta["pose"][:3, 3]
    assert np.hypot(*offset[:2]) == pytest.approx(_haversine(lat0, lon0, lat1, lon1), rel=1e-4)
    assert offset[0] < 0 and offset[1] > 0 and offset[2] == pytest.approx(116.5 - 116.43032836914)  # north-west
    np.testing.assert_allclose(frame.meta["pose"][:3, 0], [0, 1, 0], atol=0.01)  # yaw 90°: heading north
    np.testing.assert_allclose(drive.frame(0).meta["pose"][:3, 3], 0, atol=1e-9)


# --- malformed input ----------------------------------------------------------------------------

def test_velodyne_size_not_multiple_of_16(tmp_path):
    path = tmp_path / "000000.bin"
    path.write_bytes(np.zeros(10, np.float32).tobytes()[:-4] + b"\0\0")
    with pytest.raises(KittiFormatError, match=re.escape(str(path)) + ".*multiple of 16"):
        read_velodyne(path)


def _date_dir_with(tmp_path, cam_extra="", velo_text=None):
    """A raw-layout date folder with the calibration files the writer produces, optionally spoiled."""
    date_dir = tmp_path / "2011_09_26"
    date_dir.mkdir(parents=True)
    for name, data in calibration_files(KITTI_CALIB, (375, 1242)).items():
        (date_dir / name).write_bytes(data)
    if cam_extra:
        with open(date_dir / "calib_cam_to_cam.txt", "a") as handle:
            handle.write(cam_extra)
    if velo_text is not None:
        (date_dir / "calib_velo_to_cam.txt").write_text(velo_text)
    return date_dir


def test_calibration_errors_name_file_and_key(tmp_path):
    date_dir = _date_dir_with(tmp_path / "a", cam_extra="Q_rect_02: 1 2 3\n")
    with pytest.raises(KittiFormatError, match=r"calib_cam_to_cam\.txt:\d+: unknown calibration key 'Q_rect_02'"):
        read_raw_calibration(date_dir)
    date_dir = _date_dir_with(tmp_path / "b", velo_text="calib_time: now\nR: 1 0 0 0 1 0 0 0\nT: 0 0 0\n")
    with pytest.raises(KittiFormatError, match=r"calib_velo_to_cam\.txt:2: key 'R' needs 9 values, got 8"):
        read_raw_calibration(date_dir)
    date_dir = _date_dir_with(tmp_path / "c", velo_text="calib_time: now\nR: 1 0 0 0 1 0 0 0 1\n")
    with pytest.raises(KittiFormatError, match=r"calib_velo_to_cam\.txt: missing calibration key 'T'"):
        read_raw_calibration(date_dir)
    (date_dir / "calib_cam_to_cam.txt").unlink()
    with pytest.raises(KittiFormatError, match=r"calib_cam_to_cam\.txt: file is missing"):
        read_raw_calibration(date_dir)
    bad = tmp_path / "000000.txt"
    bad.write_text("P2: 1 2 3\n")
    with pytest.raises(KittiFormatError, match=re.escape(str(bad)) + ":1: key 'P2' needs 12 values, got 3"):
        read_calib_file(bad, OBJECT_CALIB_KEYS)


def test_object_label_errors(tmp_path):
    path = tmp_path / "000000.txt"
    path.write_text("Car 0 0 1 2 3 4 5 6 7 8 9 10 11\n")
    with pytest.raises(KittiFormatError, match=re.escape(str(path)) + ":1: .*15 or 16 fields, got 14"):
        read_object_labels(path)
    path.write_text("Boat 0 0 1 2 3 4 5 6 7 8 9 10 11 12\n")
    with pytest.raises(KittiFormatError, match="unknown object type 'Boat'"):
        read_object_labels(path)


def _written_drive(tmp_path, frames=3, drive=None):
    return RawDriveWriter(drive or RecordedDrive(), tmp_path, "rec-s0").write(frames, progress=False)


def test_raw_drive_missing_and_malformed_frames(tmp_path):
    path = _written_drive(tmp_path)
    drive = RawDrive(path)
    scan = path / "velodyne_points" / "data" / "0000000001.bin"
    whole = scan.read_bytes()
    scan.write_bytes(whole[:-3])
    with pytest.raises(KittiFormatError, match=re.escape(str(scan)) + ".*not a multiple of 16"):
        drive.frame(1)
    scan.write_bytes(whole)
    image = path / "image_02" / "data" / "0000000002.png"
    image.unlink()
    with pytest.raises(KittiFormatError, match=re.escape(str(image)) + ": file is missing"):
        drive.frame(2)
    labels = path / "velodyne_labels" / "data" / "0000000000.bin"
    labels.write_bytes(labels.read_bytes() + b"\0")
    with pytest.raises(KittiFormatError, match=re.escape(str(labels)) + ".*point labels, the scan has"):
        drive.frame(0)
    semantic = path / "semantic" / "data" / "0000000001.png"
    whole = semantic.read_bytes()
    semantic.write_bytes(whole[:50])
    with pytest.raises(KittiFormatError, match=re.escape(str(semantic)) + ": not a single-channel 8-bit label image"):
        drive.frame(1)
    semantic.write_bytes(whole)
    oxts = path / "oxts" / "data" / "0000000001.txt"
    oxts.write_text(" ".join(oxts.read_text().split()[:29]))
    with pytest.raises(KittiFormatError, match=re.escape(str(oxts)) + ": OXTS packet needs 30 values, got 29"):
        drive.frame(1)
    with pytest.raises(IndexError):
        drive.frame(3)
    with pytest.raises(KittiFormatError, match=re.escape(str(image)) + r": file is missing \(frame 2 of the 3"):
        RawDrive(path)  # a missing frame is found when the drive is opened
    stamps = path / "velodyne_points" / "timestamps.txt"
    stamps.write_text("\n".join(stamps.read_text().splitlines()[:2]) + "\n")
    with pytest.raises(KittiFormatError, match=re.escape(str(stamps)) + ": 2 scans"):
        RawDrive(path)
    stamps.write_text("2000-01-01 00:00:00.0\nyesterday\n")
    with pytest.raises(KittiFormatError, match=re.escape(str(stamps)) + ":2: not a KITTI timestamp"):
        RawDrive(path)
    with pytest.raises(KittiFormatError, match="named <date>_drive_<id>_sync"):
        RawDrive(tmp_path)


# --- writer: round trip, format, resume, determinism --------------------------------------------

def test_round_trip_recorded_drive(tmp_path):
    source = RecordedDrive()
    path = _written_drive(tmp_path, frames=4, drive=source)
    assert path == tmp_path / SYNTHETIC_DATE / f"{SYNTHETIC_DATE}_drive_rec-s0_sync"
    drive = RawDrive(path)
    assert len(drive) == 4 and drive.drive == "rec-s0" and drive.date == SYNTHETIC_DATE
    for name in ("P2", "R0_rect", "Tr_velo_to_cam"):
        np.testing.assert_array_equal(getattr(drive.calibration, name), getattr(KITTI_CALIB, name))
    first = source.frame(0).meta["pose"]
    for i, frame in enumerate(drive):
        expected = source.frame(i)
        np.testing.assert_array_equal(frame.image, expected.image)
        np.testing.assert_array_equal(frame.points, expected.points)
        np.testing.assert_array_equal(frame.labels, expected.labels)
        np.testing.assert_array_equal(frame.point_labels, expected.point_labels)
        assert frame.index == i and abs(frame.timestamp - expected.timestamp) < 1e-9
        # OXTS pose (KITTI devkit Mercator, translation relative to the first packet) = the world pose
        pose = expected.meta["pose"]
        np.testing.assert_allclose(frame.meta["pose"][:3, :3], pose[:3, :3], atol=1e-12)
        np.testing.assert_allclose(frame.meta["pose"][:3, 3], pose[:3, 3] - first[:3, 3], atol=1e-6)


def test_synth_command_round_trip_determinism_and_resume(tmp_path, capsys):
    profile, seed, resolution = "residential", 3, 2.0  # coarse laser: a fast but real simulated drive
    drive = SyntheticDrive(profile, seed=seed, horizontal_resolution_deg=resolution)
    expected = [drive.frame(0), drive.frame(1)]
    RawDriveWriter(Replay(drive.calibration, expected), tmp_path / "a",
                   drive_id(profile, seed, 0, resolution)).write(2, progress=False)
    argv = ["synth", "--profile", profile, "--frames", "2", "--out", str(tmp_path / "b"), "--seed", str(seed),
            "--resolution", str(resolution), "--workers", "2"]
    assert main(argv) == 0  # two worker processes, one frame each, casting with one thread
    path = Path(capsys.readouterr().out.strip())
    assert path == tmp_path / "b" / SYNTHETIC_DATE / f"{SYNTHETIC_DATE}_drive_residential-s3-r2_sync"
    assert tree_bytes(tmp_path / "b") == tree_bytes(tmp_path / "a")  # same seed, same bytes

    source = open_source(path)
    for name in ("P2", "R0_rect", "Tr_velo_to_cam"):
        np.testing.assert_array_equal(getattr(source.calibration, name), getattr(drive.calibration, name))
    first = np.asarray(expected[0].meta["pose"])
    for frame, original in zip(source, expected):
        for name in ("image", "points", "labels", "point_labels"):
            np.testing.assert_array_equal(getattr(frame, name), getattr(original, name))
        assert abs(frame.timestamp - original.timestamp) < 1e-9
        pose = np.asarray(original.meta["pose"])
        np.testing.assert_allclose(frame.meta["pose"][:3, :3], pose[:3, :3], atol=1e-12)
        np.testing.assert_allclose(frame.meta["pose"][:3, 3], pose[:3, 3] - first[:3, 3], atol=1e-6)

    # interrupted run: a truncated scan and a lost ground-truth file; the rerun redoes frame 1 only (in process)
    (path / "velodyne_labels" / "data" / "0000000001.bin").unlink()
    scan = path / "velodyne_points" / "data" / "0000000001.bin"
    scan.write_bytes(scan.read_bytes()[:1000])
    assert main(argv) == 0
    assert tree_bytes(tmp_path / "b") == tree_bytes(tmp_path / "a")


def test_open_synthetic_spec():
    source = open_source("synthetic:residential?frames=4&seed=3&resolution=2")
    assert len(source) == 4 and source.drive.seed == 3 and source.drive.horizontal_resolution_deg == 2.0
    assert source.identity.startswith("synthetic:residential?frames=4&seed=3&resolution=2.0#profile=")
    assert open_source("synthetic:residential?seed=3&resolution=2&frames=4").identity == source.identity
    with pytest.raises(IndexError):
        source.frame(4)
    with pytest.raises(SourceSpecError, match="'synthetic:moon'.*unknown profile 'moon'"):
        open_source("synthetic:moon")


@needs_data
def test_written_calibration_is_kittis_format(tmp_path):
    path = _written_drive(tmp_path, frames=1, drive=RecordedDrive(shape=(375, 1242)))
    written = (path.parent / "calib_cam_to_cam.txt").read_text().splitlines()
    real = (RAW_CALIB / "calib_cam_to_cam.txt").read_text().splitlines()
    for key in ("P_rect_02", "R_rect_00", "S_rect_02"):
        assert [l for l in written if l.startswith(key + ":")] == [l for l in real if l.startswith(key + ":")]
    keys = lambda lines: [line.split(":")[0] for line in lines]
    assert keys(written) == [k for k in keys(real) if not k.endswith(("_01", "_03"))]  # KITTI's order, cameras 0, 2
    written = (path.parent / "calib_velo_to_cam.txt").read_text().splitlines()
    real = (RAW_CALIB / "calib_velo_to_cam.txt").read_text().splitlines()
    assert written[1:] == real[1:]  # all but calib_time, byte for byte


def test_rotation_rpy_and_timestamps():
    rng = np.random.default_rng(0)
    for roll, pitch, yaw in rng.uniform([-3, -1.5, -3], [3, 1.5, 3], (20, 3)):
        np.testing.assert_allclose(rotation_to_rpy(oxts_rotation(roll, pitch, yaw)), (roll, pitch, yaw), atol=1e-12)
    assert timestamp_text(3723.000000001) == "2000-01-01 01:02:03.000000001"
    assert timestamp_text(86400.5) == "2000-01-02 00:00:00.500000000"
    with pytest.raises(ValueError, match="timestamp"):
        timestamp_text(-1.0)


def test_resume_after_interruption_gives_identical_bytes(tmp_path):
    reference = _written_drive(tmp_path / "ref", frames=5)
    expected = tree_bytes(reference.parents[1])

    out = tmp_path / "resumed"
    with pytest.raises(RuntimeError, match="interrupted at frame 3"):
        RawDriveWriter(RecordedDrive(fail_at=3), out, "rec-s0").write(5, progress=False)
    assert len(RawDrive(out / reference.relative_to(reference.parents[1]))) == 3
    source = RecordedDrive()
    RawDriveWriter(source, out, "rec-s0").write(5, progress=False)
    assert source.calls == [3, 4]
    assert tree_bytes(out) == expected

    # a truncated PNG, a missing label file and a lost timestamp line are redone, nothing else
    drive_dir = out / reference.relative_to(reference.parents[1])
    image = drive_dir / "image_02" / "data" / "0000000001.png"
    image.write_bytes(image.read_bytes()[:-20])
    (drive_dir / "semantic" / "data" / "0000000002.png").unlink()
    stamps = drive_dir / "oxts" / "timestamps.txt"
    stamps.write_text("\n".join(stamps.read_text().splitlines()[:4]) + "\n")
    source = RecordedDrive()
    RawDriveWriter(source, out, "rec-s0").write(5, progress=False)
    assert source.calls == [1, 2, 4]
    assert tree_bytes(out) == expected
    assert not list(out.rglob("*.tmp"))

    source = RecordedDrive()  # a longer run extends the drive; a shorter one leaves it whole
    RawDriveWriter(source, out, "rec-s0").write(7, progress=False)
    assert source.calls == [5, 6] and len(RawDrive(drive_dir)) == 7
    RawDriveWriter(source, out, "rec-s0").write(2, progress=False)
    assert source.calls == [5, 6] and len(RawDrive(drive_dir)) == 7


def test_workers_write_the_same_bytes_in_order_and_resume(tmp_path):
    expected = tree_bytes(_written_drive(tmp_path / "ref", frames=6).parents[1])  # one process
    out = tmp_path / "parallel"
    writer = RawDriveWriter(RecordedDrive(fail_at=3), out, "rec-s0")
    with pytest.raises(RuntimeError, match="interrupted at frame 3"):  # raised in a worker, re-raised here
        writer.write(6, progress=False, workers=2)
    assert len(RawDrive(writer.path)) == 3
    assert not writer.files(4)["image"].exists()  # frame 4 may be simulated already, but is written in order only
    RawDriveWriter(RecordedDrive(), out, "rec-s0").write(6, progress=False, workers=3)  # resumes with frames 3..5
    assert tree_bytes(out) == expected and not list(out.rglob("*.tmp"))
    for workers in (0, 1.5, True):
        with pytest.raises(ValueError, match=re.escape(f"workers must be an integer ≥ 1, got {workers!r}")):
            RawDriveWriter(RecordedDrive(), out, "rec-s0").write(6, progress=False, workers=workers)
    unpicklable = RecordedDrive()
    unpicklable.frame = lambda index: RecordedDrive().frame(index)
    with pytest.raises(ValueError, match="workers=2: the drive .* cannot be sent to worker processes"):
        RawDriveWriter(unpicklable, tmp_path / "other", "rec-s0").write(3, progress=False, workers=2)


def test_start_offsets_the_written_frames(tmp_path):
    assert drive_id("rural", 4) == "rural-s4" and drive_id("rural", 4, start=20, resolution=0.5) == "rural-s4-r0.5-f20"
    source = RecordedDrive()
    path = RawDriveWriter(source, tmp_path, drive_id("rec", 0, start=2)).write(2, start=2, progress=False)
    assert source.calls == [2, 3] and path.name.endswith("_drive_rec-s0-f2_sync")
    drive = RawDrive(path)
    np.testing.assert_array_equal(drive.frame(0).points, RecordedDrive().frame(2).points)
    assert drive.frame(1).timestamp == pytest.approx(RecordedDrive().frame(3).timestamp, abs=1e-9)


def test_other_calibration_in_same_folder_is_refused(tmp_path):
    _written_drive(tmp_path, frames=1)
    other = RecordedDrive()
    other.calibration = Calibration(KITTI_CALIB.P2 * 1.01, KITTI_CALIB.R0_rect, KITTI_CALIB.Tr_velo_to_cam)
    with pytest.raises(ValueError, match=r"calib_cam_to_cam\.txt: holds a different calibration"):
        RawDriveWriter(other, tmp_path, "other-s0").write(1, progress=False)


# --- source specs -------------------------------------------------------------------------------

@needs_data
def test_open_source_object_folder():
    for spec in (OBJECT, OBJECT / "training"):
        source = open_source(spec)
        assert isinstance(source, ObjectDataset) and len(source) == 3
        assert source.identity == open_source(str(spec)).identity
        assert len(list(source)) == 3


def test_open_source_raw_drive_and_errors(tmp_path):
    path = _written_drive(tmp_path, frames=2)
    source = open_source(str(path))
    assert isinstance(source, RawDrive) and len(source) == 2 and str(path.resolve()) in source.identity
    for spec, message in ((tmp_path / "nowhere", "no such folder"), (tmp_path, "neither a KITTI raw drive"),
                          ("synthetic:", "no profile"), ("synthetic:x?frames=0", "frames='0' is out of range"),
                          ("synthetic:x?colour=red", "unknown option 'colour'"),
                          ("synthetic:x?seed=one", "seed='one' is not a number")):
        with pytest.raises(SourceSpecError, match=re.escape(repr(str(spec))) + ".*" + re.escape(message)):
            open_source(spec)
    shutil.rmtree(path / "image_02")
    with pytest.raises(SourceSpecError, match=re.escape(str(path)) + ".*timestamps.txt: file is missing"):
        open_source(path)


@pytest.mark.parametrize("text, kind, argument, options", [
    ("synthetic:residential", "synthetic", "residential", ()),
    ("synthetic:pedestrian-zone?shift=dusk:0.6,fog:0.3", "synthetic", "pedestrian-zone",
     (("shift", (("dusk", 0.6), ("fog", 0.3))),)),
    ("synthetic:my/evening.yaml?resolution=2.0&frames=4&seed=3", "synthetic", "my/evening.yaml",
     (("frames", 4), ("seed", 3), ("resolution", 2.0))),
    ("kitti:2011_09_29_drive_0071", "kitti", "2011_09_29_drive_0071", ()),
    ("kitti:../data/2011_09_26/2011_09_26_drive_0093_sync", "kitti", "../data/2011_09_26/2011_09_26_drive_0093_sync",
     ()),
    ("prepared:cache/0093", "prepared", "cache/0093", ()),
])
def test_source_specs_parse_once_and_print_canonically(text, kind, argument, options):
    from cqp_env.sources.spec import SourceSpec

    spec = SourceSpec.parse(text)
    assert (spec.kind, spec.argument, spec.options) == (kind, argument, options)
    assert SourceSpec.parse(str(spec)) == spec and SourceSpec.parse(spec) is spec
    assert str(SourceSpec.parse("synthetic:rural?seed=3&frames=4&resolution=2")) == \
        "synthetic:rural?frames=4&seed=3&resolution=2.0"  # options in canonical order, numbers typed
    assert SourceSpec.parse("some/drive_sync") == SourceSpec("kitti", "some/drive_sync")  # a bare folder


@pytest.mark.parametrize("text, message", [
    ("ftp:frames", "unknown kind 'ftp'"),
    ("kitti:", "no folder or drive after 'kitti:'"),
    ("synthetic:rural?shift=dusk:1.5", "shift 'dusk:1.5': the severity must be a number in [0, 1]"),
    ("synthetic:rural?shift=dusk:-0.1", "shift 'dusk:-0.1': the severity must be a number in [0, 1]"),
    ("synthetic:rural?shift=dusk", "shift 'dusk': the severity must be a number in [0, 1]"),
    ("synthetic:rural?shift=dusk:0.5,haze:0.2", "shift 'haze:0.2': unknown overlay 'haze'"),
    ("synthetic:rural?seed=1&seed=2", "option 'seed' given twice"),
    ("synthetic:rural?seed", "are not key=value pairs"),
])
def test_bad_source_specs_name_the_spec_and_the_bad_part(text, message):
    from cqp_env.sources.spec import SourceSpec

    with pytest.raises(SourceSpecError, match=re.escape(repr(text)) + ".*" + re.escape(message)):
        SourceSpec.parse(text)


def test_kitti_drive_ids_are_found_under_the_kitti_root(tmp_path, monkeypatch):
    path = _written_drive(tmp_path, frames=2)  # <tmp>/2000_01_01/2000_01_01_drive_rec-s0_sync
    monkeypatch.setenv("CQP_ENV_KITTI", str(tmp_path))
    source = open_source("kitti:2000_01_01_drive_rec-s0")
    assert isinstance(source, RawDrive) and source.path == path and len(source) == 2
    monkeypatch.setenv("CQP_ENV_KITTI", str(tmp_path / "elsewhere"))
    with pytest.raises(SourceSpecError, match=r"'kitti:2000_01_01_drive_rec-s0': no drive folder .*elsewhere.*"
                                              r"2000_01_01_drive_rec-s0_sync under the KITTI root"):
        open_source("kitti:2000_01_01_drive_rec-s0")
    assert main(["prepare", "kitti:2000_01_01_drive_rec-s0", "--out", str(tmp_path / "c"), "--kitti", "/nowhere"]) == 2


def test_synth_and_open_source_take_a_user_profile_that_extends_a_shipped_one(tmp_path, capsys):
    profile = tmp_path / "evening.yaml"
    profile.write_text("extends: residential\nname: evening\nlighting: {exposure: 0.4}\n")
    argv = ["synth", "--profile", str(profile), "--frames", "1", "--out", str(tmp_path / "out"), "--resolution", "2",
            "--workers", "1"]
    assert main(argv) == 0
    path = Path(capsys.readouterr().out.strip())
    assert path == tmp_path / "out" / SYNTHETIC_DATE / f"{SYNTHETIC_DATE}_drive_evening-s0-r2_sync"
    written = open_source(path).frame(0)
    expected = open_source(f"synthetic:{profile}?frames=1&resolution=2").frame(0)
    np.testing.assert_array_equal(written.image, expected.image)
    assert expected.meta["profile"] == "evening" and expected.image.mean() < open_source(
        "synthetic:residential?frames=1&resolution=2").frame(0).image.mean()
    profile.write_text("extends: residential\nlighting: {exposure: [2, 1]}\n")
    assert main(argv) == 2
    assert re.search(r"cqp-env synth: .*evening\.yaml: lighting\.exposure: need 0 <= lo <= hi", capsys.readouterr().err)
