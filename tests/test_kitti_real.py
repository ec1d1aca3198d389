"""Real KITTI layouts through `kitti:`: labelled-image folders (class-id or colour labels) and odometry /
SemanticKITTI sequences (sparse frames, uint32 point labels, joined pixel labels); scanless frames through the
pipeline; ground truth from pixels or laser points; models chosen by the frames' provenance.

Readers are tested on small files written here, and on ../shared/data where it exists (skipped otherwise).
"""
import warnings
from pathlib import Path

import cv2
import numpy as np
import pytest

from cqp_env import cli
from cqp_env.classes import BUILDING, GROUND, PEDESTRIAN, SKY, UNKNOWN, UNLABELLED, VEGETATION, VEHICLE
from cqp_env.metrics import scoring_unit
from cqp_env.perception.cache import load_prepared, prepare_source
from cqp_env.perception.fcn import ForegroundFCN
from cqp_env.perception.pipeline import PerceptionModels, PerceptionSettings, model_sets, prepare_frame
from cqp_env.perception.plda import PLDA
from cqp_env.perception.projection import project_to_image
from cqp_env.sources import SourceSpecError, open_source
from cqp_env.sources.kitti import (SIMULATED_MARKER, KittiFormatError, LabelledImages, ObjectDataset, OdometrySequence,
                                   RawDrive)
from cqp_env.sources.spec import SourceSpec

DATA = Path(__file__).resolve().parents[1] / ".." / "shared" / "data"
needs_data = pytest.mark.skipif(not (DATA / "kitti_unizg").is_dir() or not (DATA / "semantickitti").is_dir(),
                                reason=f"real KITTI frames (kitti_unizg, semantickitti) not found under {DATA}")
SMALL = PerceptionSettings(n_segments=60)
PALETTE = """sky
128 128 128
building
128 0 0
road
128 64 128
vegetation
128 128 0
car
64 0 128
pole
192 192 128
cyclist
0 128 192
ignore
0 0 0
"""
# P2 of KITTI odometry sequence 08 and a Tr that maps Velodyne (x forward, y left, z up) to camera axes
P2 = np.array([[707.0912, 0, 601.8873, 46.88783], [0, 707.0912, 183.1104, 0.1178601], [0, 0, 1, 0.006203223]])
P2_HALF = np.diag([0.5, 0.5, 1.0]) @ P2  # the same camera at half the resolution (620×188)
TR = np.array([[0.0, -1, 0, 0], [0, 0, -1, -0.08], [1, 0, 0, -0.27]])


def write_png(path, array):
    path.parent.mkdir(parents=True, exist_ok=True)
    assert cv2.imwrite(str(path), array)


def class_image(shape=(37, 53)):
    """A label image of class ids: sky on top, building, vegetation, ground below, a vehicle box, unlabelled corner."""
    labels = np.full(shape, SKY, np.uint8)
    labels[10:20] = BUILDING
    labels[20:26] = VEGETATION
    labels[26:] = GROUND
    labels[22:32, 30:45] = VEHICLE
    labels[:2, :2] = UNLABELLED
    return labels


def camera_image(labels, seed=0):
    rng = np.random.default_rng(seed)
    colours = rng.integers(0, 256, (256, 3)).astype(np.uint8)
    return colours[labels]


def labelled_folder(root, names=("00_000020", "05_000160", "street"), colour=False, alpha=False):
    """A labelled-image folder of odd-sized frames, with class-id labels or colour labels and class_colors.txt."""
    rgb = {SKY: (128, 128, 128), BUILDING: (128, 0, 0), GROUND: (128, 64, 128), VEGETATION: (128, 128, 0),
           VEHICLE: (64, 0, 128), UNLABELLED: (0, 0, 0)}
    for k, name in enumerate(names):
        labels = class_image((37 + k, 53 + 2 * k))
        write_png(root / "image" / f"{name}.png", camera_image(labels, k))
        if colour:
            painted = np.zeros(labels.shape + (3,), np.uint8)
            for class_id, colour_rgb in rgb.items():
                painted[labels == class_id] = colour_rgb
            painted[5, 5] = (120, 126, 131)  # anti-aliased: nearest is sky's grey
            bgr = painted[..., ::-1]
            if alpha:
                bgr = np.dstack([bgr, np.full(labels.shape, 255, np.uint8)])
                bgr[0, 10, 3] = 0  # a transparent pixel: unlabelled
            write_png(root / "label" / f"{name}.png", np.ascontiguousarray(bgr))
        else:
            write_png(root / "label" / f"{name}.png", labels)
    if colour:
        (root / "class_colors.txt").write_text(PALETTE)
    return root


# ------------------------------------------------------------------------------------------------ labelled images
def test_labelled_folder_of_class_ids_reads_scanless_frames_of_any_size(tmp_path):
    folder = labelled_folder(tmp_path / "set")
    source = open_source(f"kitti:{folder}")
    assert isinstance(source, LabelledImages) and len(source) == 3
    assert source.provenance == "real" and not source.has_scans
    assert source.names == ["00_000020", "05_000160", "street"]
    first, last = source.frame(0), source.frame(2)
    assert (first.drive, first.index) == ("00", 20) and (last.drive, last.index) == ("street", 2)
    assert first.image.shape == (37, 53, 3) and last.image.shape == (39, 57, 3)
    assert first.points.shape == (0, 4) and first.calib is None and not first.has_scan
    np.testing.assert_array_equal(first.labels, class_image())
    np.testing.assert_array_equal(source.pixel_labels(2, (39, 57)), class_image((39, 57)))


def test_colour_labels_take_the_nearest_palette_colour(tmp_path):
    for alpha in (False, True):
        folder = labelled_folder(tmp_path / f"colour{alpha}", colour=True, alpha=alpha)
        frame = open_source(f"kitti:{folder}").frame(0)
        expected = class_image()
        expected[5, 5] = SKY
        if alpha:
            expected[0, 10] = UNLABELLED
        np.testing.assert_array_equal(frame.labels, expected)


def test_palette_maps_the_zagreb_names_to_the_seven_classes(tmp_path):
    from cqp_env.sources.kitti import read_class_colours

    (tmp_path / "class_colors.txt").write_text(PALETTE)
    colours, classes = read_class_colours(tmp_path / "class_colors.txt")
    mapping = {tuple(c): int(k) for c, k in zip(colours.tolist(), classes)}
    assert mapping == {(0, 0, 0): UNLABELLED, (128, 128, 128): SKY, (128, 0, 0): BUILDING, (128, 64, 128): GROUND,
                       (128, 128, 0): VEGETATION, (64, 0, 128): VEHICLE, (192, 192, 128): UNKNOWN,
                       (0, 128, 192): PEDESTRIAN}


def test_labelled_folder_errors_name_the_file_and_field(tmp_path):
    folder = labelled_folder(tmp_path / "set")
    (folder / "label" / "street.png").unlink()
    with pytest.raises(SourceSpecError, match=r"label/street\.png: file is missing"):
        open_source(f"kitti:{folder}")
    folder = labelled_folder(tmp_path / "ids")
    bad = class_image()
    bad[3, 3] = 17
    write_png(folder / "label" / "00_000020.png", bad)
    with pytest.raises(KittiFormatError, match=r"00_000020\.png: class ids must lie in 0\.\.6 .* found \[17\]"):
        open_source(f"kitti:{folder}").frame(0)
    folder = labelled_folder(tmp_path / "colour", colour=True)
    (folder / "class_colors.txt").write_text(PALETTE.replace("cyclist", "bicycle"))
    with pytest.raises(SourceSpecError, match=r"class_colors\.txt:13: unknown class name 'bicycle'"):
        open_source(f"kitti:{folder}")
    (folder / "class_colors.txt").write_text(PALETTE.replace("128 0 0", "128 0"))
    with pytest.raises(SourceSpecError, match=r"class_colors\.txt:4: colour of 'building' must be 'R G B'"):
        open_source(f"kitti:{folder}")
    folder = labelled_folder(tmp_path / "sizes")
    write_png(folder / "label" / "street.png", class_image((10, 10)))
    with pytest.raises(KittiFormatError, match=r"street\.png: label image is \(10, 10\), the camera image is \(39, 57\)"):
        open_source(f"kitti:{folder}").frame(2)


def test_relabelling_a_frame_changes_the_identity(tmp_path):
    folder = labelled_folder(tmp_path / "set", colour=True)
    before = open_source(f"kitti:{folder}").identity
    relabelled = cv2.imread(str(folder / "label" / "street.png"))
    relabelled[0, 0] = (0, 0, 128)
    write_png(folder / "label" / "street.png", relabelled)
    after = open_source(f"kitti:{folder}").identity
    (folder / "class_colors.txt").write_text(PALETTE.replace("pole", "sign"))
    assert len({before, after, open_source(f"kitti:{folder}").identity}) == 3


# ----------------------------------------------------------------------------------------------- odometry sequence
def semantic_ids(points):
    """SemanticKITTI ids by where a point lies: road (40) below −1.5 m, car (10) in a box ahead, building (50)."""
    ids = np.full(len(points), 50, np.uint32)
    ids[points[:, 2] < -1.5] = 40
    ids[(points[:, 0] > 7) & (points[:, 0] < 9) & (np.abs(points[:, 1]) < 1)] = 252  # a moving car
    return ids


def sequence_folder(root, numbers=(3, 17), labels=True, scans=True, name="08", shape=(188, 620)):
    """ROOT/sequences/SS with calib.txt (P0..P3, Tr), images, scans and SemanticKITTI labels with instance bits."""
    folder = root / "sequences" / name
    folder.mkdir(parents=True)
    row = " ".join(f"{v:.12e}" for v in P2_HALF.ravel())
    (folder / "calib.txt").write_text("".join(f"P{k}: {row}\n" for k in range(4)) +
                                      "Tr: " + " ".join(f"{v:.12e}" for v in TR.ravel()) + "\n")
    rng = np.random.default_rng(0)
    for number in numbers:
        write_png(folder / "image_2" / f"{number:06d}.png", rng.integers(0, 256, shape + (3,)).astype(np.uint8))
        if not scans:
            continue
        x, y = np.meshgrid(np.linspace(3, 30, 60), np.linspace(-8, 8, 40))
        ground = np.stack([x.ravel(), y.ravel(), np.full(x.size, -1.73)], 1)
        wall = np.stack([np.full(400, 20.0), rng.uniform(-8, 8, 400), rng.uniform(-1.7, 3, 400)], 1)
        car = np.stack([np.full(200, 8.0), rng.uniform(-0.9, 0.9, 200), rng.uniform(-1.4, 0, 200)], 1)
        xyz = np.vstack([ground, wall, car])
        points = np.hstack([xyz, rng.uniform(0, 1, (len(xyz), 1))]).astype("<f4")
        (folder / "velodyne").mkdir(exist_ok=True)
        points.tofile(folder / "velodyne" / f"{number:06d}.bin")
        if labels:
            (folder / "labels").mkdir(exist_ok=True)
            instance = np.uint32(7) << np.uint32(16)
            (semantic_ids(points) | instance).astype("<u4").tofile(folder / "labels" / f"{number:06d}.label")
    return folder


def test_sequence_reads_sparse_frames_calibration_and_point_labels(tmp_path):
    folder = sequence_folder(tmp_path)
    source = open_source(f"kitti:{folder}")
    assert isinstance(source, OdometrySequence) and len(source) == 2 and source.numbers == [3, 17]
    assert source.provenance == "real" and source.has_scans
    frame = source.frame(1)
    assert (frame.drive, frame.index, frame.timestamp) == ("08", 17, pytest.approx(1.7))
    np.testing.assert_array_equal(frame.calib.P2, P2_HALF)
    np.testing.assert_array_equal(frame.calib.R0_rect, np.eye(3))
    np.testing.assert_array_equal(frame.calib.Tr_velo_to_cam, TR)
    expected = np.select([semantic_ids(frame.points) == 40, semantic_ids(frame.points) == 252], [GROUND, VEHICLE],
                         BUILDING)
    np.testing.assert_array_equal(frame.point_labels, expected)
    assert frame.labels is None
    with pytest.raises(IndexError):
        source.frame(2)


def test_sequence_joins_pixel_labels_by_sequence_and_frame_name(tmp_path):
    folder = sequence_folder(tmp_path)
    labels = tmp_path / "dense"
    write_png(labels / "image" / "08_000017.png", np.zeros((188, 620, 3), np.uint8))
    write_png(labels / "label" / "08_000017.png", class_image((188, 620)))
    spec = SourceSpec.parse(f"kitti:{folder}?pixel_labels={labels}")
    assert str(spec) == f"kitti:{folder}?pixel_labels={labels}" and spec.option("pixel_labels") == str(labels)
    source = open_source(spec)
    assert source.frame(0).labels is None
    np.testing.assert_array_equal(source.frame(1).labels, class_image((188, 620)))
    assert source.frame(1).meta["pixel_labels"] == "08_000017"
    plain = open_source(f"kitti:{folder}").identity
    assert source.identity != plain and source.identity.startswith(plain)
    relative = SourceSpec.parse("kitti:sequences/08?pixel_labels=dense").resolved(tmp_path)
    assert str(relative) == f"kitti:{tmp_path / 'sequences' / '08'}?pixel_labels={tmp_path / 'dense'}"


def test_point_labels_are_part_of_the_identity(tmp_path):
    folder = sequence_folder(tmp_path)
    before = open_source(f"kitti:{folder}").identity
    path = folder / "labels" / "000003.label"
    ids = np.fromfile(path, "<u4")
    ids[0] = 10
    ids.tofile(path)
    assert open_source(f"kitti:{folder}").identity != before


def test_sequence_errors_name_the_file_and_field(tmp_path):
    empty = tmp_path / "empty" / "sequences" / "04"
    empty.mkdir(parents=True)
    (empty / "calib.txt").write_text("P2: " + " ".join(["1"] * 12) + "\nTr: " + " ".join(["0"] * 12) + "\n")
    with pytest.raises(SourceSpecError, match=r"04: the sequence holds no frames"):
        open_source(f"kitti:{empty}")
    folder = sequence_folder(tmp_path / "a")
    (folder / "calib.txt").write_text((folder / "calib.txt").read_text().replace("Tr:", "Tx:"))
    with pytest.raises(SourceSpecError, match=r"calib\.txt:5: unknown calibration key 'Tx'"):
        open_source(f"kitti:{folder}")
    (folder / "calib.txt").write_text("P2: " + " ".join(["1"] * 12) + "\n")
    with pytest.raises(SourceSpecError, match=r"calib\.txt: missing calibration key 'Tr'"):
        open_source(f"kitti:{folder}")
    folder = sequence_folder(tmp_path / "b")
    np.array([1, 2, 3], "<u4").tofile(folder / "labels" / "000017.label")
    with pytest.raises(KittiFormatError, match=r"000017\.label: holds 12 bytes, the scan's \d+ points need"):
        open_source(f"kitti:{folder}").frame(1)
    ids = np.full(np.fromfile(folder / "velodyne" / "000017.bin", "<f4").size // 4, 40, "<u4")
    ids[5] = 123 | (4 << 16)
    ids.tofile(folder / "labels" / "000017.label")
    with pytest.raises(KittiFormatError, match=r"000017\.label: semantic id 123 \(low 16 bits\) is not a SemanticKITTI"):
        open_source(f"kitti:{folder}").frame(1)
    (folder / "velodyne" / "000003.bin").unlink()
    with pytest.raises(SourceSpecError, match=r"velodyne/000003\.bin: file is missing"):
        open_source(f"kitti:{folder}")


def test_bad_kitti_options_are_spec_errors(tmp_path):
    with pytest.raises(SourceSpecError, match="unknown option 'frames'"):
        SourceSpec.parse("kitti:seq?frames=3")
    with pytest.raises(SourceSpecError, match="needs a folder"):
        SourceSpec.parse("kitti:seq?pixel_labels=")
    folder = labelled_folder(tmp_path / "set")
    with pytest.raises(SourceSpecError, match="pixel_labels is for odometry sequences"):
        open_source(f"kitti:{folder}?pixel_labels={folder}")


def test_layout_detection_keeps_raw_and_object_folders(tmp_path):
    """An object split also has image_2/ and velodyne/ (and calib/); a raw drive has image_02/."""
    split = tmp_path / "object" / "training"
    for sub in ("image_2", "velodyne", "calib"):
        (split / sub).mkdir(parents=True)
    np.zeros((3, 4), "<f4").tofile(split / "velodyne" / "000000.bin")
    assert isinstance(open_source(f"kitti:{split}"), ObjectDataset)
    assert isinstance(open_source(f"kitti:{tmp_path / 'object'}"), ObjectDataset)
    with pytest.raises(SourceSpecError, match="neither a KITTI raw drive .* nor a labelled-image folder"):
        open_source(f"kitti:{tmp_path}")


def test_synthesised_drives_are_marked_simulated(tmp_path):
    from cqp_env.sources.synthetic.writer import write_synthetic_drive

    path = write_synthetic_drive("urban-traffic", tmp_path, frames=1, progress=False, workers=1)
    assert (path / SIMULATED_MARKER).is_file()
    drive = open_source(f"kitti:{path}")
    assert isinstance(drive, RawDrive) and drive.provenance == "simulated"
    assert drive.frame(0).meta["provenance"] == "simulated"
    (path / SIMULATED_MARKER).unlink()
    assert RawDrive(path).provenance == "real"


# ------------------------------------------------------------------------------------------------ the pipeline
@pytest.fixture(scope="module")
def model_files(tmp_path_factory):
    """A pLDA fitted on a labelled image's own superpixels and an untrained FCN, as files."""
    from cqp_env.perception.training import plda_samples

    folder = tmp_path_factory.mktemp("models")
    labels = class_image((90, 300))
    frame = LabelledImages(labelled_folder(folder / "frames", names=("a",))).frame(0)
    frame.labels, frame.image = labels, camera_image(labels)
    X, y = plda_samples(frame, n_segments=200)
    with warnings.catch_warnings():  # the vehicle box is one superpixel: its covariance is the shrunk pooled one
        warnings.simplefilter("ignore", UserWarning)
        PLDA().fit(X, y).save(folder / "plda.npz")
    ForegroundFCN(seed=0).save(folder / "fcn.npz")
    return folder / "plda.npz", folder / "fcn.npz"


def test_a_scanless_frame_has_no_laser_side_and_is_scored_on_pixels(tmp_path, model_files):
    frame = open_source(f"kitti:{labelled_folder(tmp_path / 'set')}").frame(0)
    problem = prepare_frame(frame, SMALL, PerceptionModels.load(*model_files))
    assert problem.n_groups == 0 and not problem.laser_hit.any() and not problem.on_ground.any()
    assert (problem.agree == -1).all() and not problem.differ.any()
    assert problem.meta["laser"] is False and problem.meta["ground_truth"] == "pixels"
    assert (problem.gt >= 0).mean() > 0.9
    assert scoring_unit(problem, frame.labels) == "pixels" and scoring_unit(problem) == "superpixels"
    sequence = open_source(f"kitti:{sequence_folder(tmp_path / 'images only', scans=False)}")  # no velodyne/
    assert not sequence.has_scans and sequence.frame(0).points.shape == (0, 4)
    problem = prepare_frame(sequence.frame(0), SMALL, PerceptionModels.load(*model_files))
    assert problem.n_groups == 0 and problem.meta["ground_truth"] == "none" and scoring_unit(problem) == "none"


def test_laser_points_give_the_ground_truth_without_pixel_labels(tmp_path, model_files):
    source = open_source(f"kitti:{sequence_folder(tmp_path)}")
    frame = source.frame(0)
    problem = prepare_frame(frame, SMALL, PerceptionModels.load(*model_files))
    assert problem.meta["ground_truth"] == "laser_points" and problem.meta["laser"] is True
    assert scoring_unit(problem) == "superpixels of laser points"
    # independent count: the majority label of the points on each superpixel, superpixel by superpixel
    projection = project_to_image(frame.calib, frame.points, problem.superpixels.shape)
    owner = problem.superpixels[projection.row, projection.col]
    for k in range(problem.m):
        mine = frame.point_labels[projection.index[owner == k]]
        assert problem.gt[k] == (np.bincount(mine, minlength=7).argmax() if len(mine) else -1)
    assert VEHICLE in problem.gt and GROUND in problem.gt


def test_prepare_chooses_the_models_by_provenance_and_records_them(tmp_path, model_files):
    folder = labelled_folder(tmp_path / "set")
    paths = prepare_source(f"kitti:{folder}", tmp_path / "cache", settings=SMALL, workers=1, progress=False)
    prepared = load_prepared(paths[0].parent)
    assert prepared.manifest["models"]["set"] == "real" and prepared.manifest["has_scans"] is False
    assert prepared.manifest["models"]["pLDA"] == str(model_sets()["real"]["pLDA"])
    assert prepared[0].meta["models"] == prepared.manifest["models"]
    other = prepare_source(f"kitti:{folder}", tmp_path / "cache", settings=SMALL, workers=1, progress=False,
                           model_set="simulated")
    assert other[0].parent != paths[0].parent  # another classifier: another cache
    assert load_prepared(other[0].parent).manifest["models"]["set"] == "simulated"
    custom = prepare_source(f"kitti:{folder}", tmp_path / "cache", settings=SMALL, workers=1, progress=False,
                            plda_path=model_files[0], fcn_path=model_files[1])
    assert load_prepared(custom[0].parent).manifest["models"]["pLDA"] == str(model_files[0])
    with pytest.raises(ValueError, match="model set 'dusk' is not shipped"):
        PerceptionModels.load(model_set="dusk")


def test_run_on_a_source_without_scans_stops_with_one_message(tmp_path, capsys):
    folder = labelled_folder(tmp_path / "set")
    scenario = tmp_path / "real.yaml"
    scenario.write_text(f"name: real\nsegments:\n  - name: zagreb\n    source: kitti:{folder}\n"
                        "    stand_in: synthetic:urban-traffic\n    frames: 2\nlearners: [frozen]\nseeds: [0]\n")
    assert cli.main(["run", str(scenario), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "has no laser scans, and online learning needs laser references" in err[0]
    assert not (tmp_path / "out" / ".cache" / "prepared").exists()  # stopped before preparing a frame


# --------------------------------------------------------------------------------------------- ../shared/data
@needs_data
def test_real_labelled_test_frames_read_at_their_odometry_sizes():
    source = open_source(f"kitti:{DATA / 'kitti_unizg' / 'test'}")
    assert len(source) == 19 and not source.has_scans
    sizes = {source.frame(i).image.shape[:2] for i in range(len(source))}
    assert sizes == {(376, 1241), (370, 1226)}
    counts = np.zeros(256, np.int64)
    for i in range(len(source)):
        counts += np.bincount(source.frame(i).labels.ravel(), minlength=256)
    shares = counts[:7] / counts[:7].sum()
    assert shares[VEGETATION] == pytest.approx(0.40, abs=0.01) and shares[VEHICLE] == pytest.approx(0.02, abs=0.01)


@needs_data
def test_real_scans_agree_with_the_pixel_labels_where_they_project():
    """README: projected with P2·Tr, the scan's classes agree with the pixel labels on 91–93 % of in-image points."""
    for sequence in ("00", "08"):
        source = open_source(f"kitti:{DATA / 'semantickitti' / 'sequences' / sequence}"
                             f"?pixel_labels={DATA / 'kitti_unizg' / 'test'}")
        assert source.numbers == ([0] if sequence == "00" else [720, 1500])
        for i in range(len(source)):
            frame = source.frame(i)
            projection = project_to_image(frame.calib, frame.points, frame.image.shape[:2])
            points, pixels = frame.point_labels[projection.index], frame.labels[projection.row, projection.col]
            both = (points != UNLABELLED) & (pixels != UNLABELLED)
            assert both.sum() > 15000
            assert 0.90 <= (points[both] == pixels[both]).mean() <= 0.94
