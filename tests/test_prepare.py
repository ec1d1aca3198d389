"""The Frame → FrameProblem pipeline, its settings hash, the prepared-frame cache and `cqp-env prepare`."""
import os
from pathlib import Path

import numpy as np
import pytest

from cqp_env import cli
from cqp_env.core.classes import BUILDING, GROUND, PEDESTRIAN, SKY, UNLABELLED, VEHICLE
from cqp_env.perception.cache import cache_key, frame_path, load_prepared, prepare_source
from cqp_env.perception.fcn import ForegroundFCN
from cqp_env.perception.pipeline import PerceptionModels, PerceptionSettings, prepare_frame
from cqp_env.perception.plda import PLDA
from cqp_env.perception.references import agree_labels, differ_sets, laser_classes
from cqp_env.core.problem import LASER_STATS, FrameProblem, ProblemError
from cqp_env.sources.frame import Calibration, Frame

KITTI_OBJECT = Path(__file__).resolve().parents[1] / ".." / "shared" / "data" / "kitti_object"
SMALL = PerceptionSettings(n_segments=150)


class BoxStreet:
    """A tiny street rendered with numpy: road plane, a building wall and a box-shaped car, seen by a
    160×480 camera and a scanner at the camera's origin (velo x forward, y left, z up)."""

    identity = "test:box-street"

    def __init__(self, frames=4):
        self.frames = frames
        self.calib = Calibration(np.array([[200.0, 0, 240, 0], [0, 200, 60, 0], [0, 0, 1, 0]]), np.eye(3),
                                 np.array([[0.0, -1, 0, 0], [0, 0, -1, 0], [1, 0, 0, 0]]))

    def __len__(self):
        return self.frames

    def frame(self, i):
        x, y = np.meshgrid(np.arange(2.0, 30, 0.25), np.arange(-15, 15, 0.25))
        road = np.stack([x.ravel(), y.ravel(), np.full(x.size, -1.73)], 1)
        wy, wz = np.meshgrid(np.arange(-15, 15, 0.15), np.arange(-1.6, 6, 0.15))
        wall = np.stack([np.full(wy.size, 30.0), wy.ravel(), wz.ravel()], 1)
        cx = 9.0 + 0.5 * i  # the car drives away
        cy, cz = np.meshgrid(np.arange(-1.5, 1.5, 0.05), np.arange(-1.6, 0.4, 0.05))
        car = np.stack([np.full(cy.size, cx), cy.ravel(), cz.ravel()], 1)  # its rear face
        (left, top), (right, bottom) = self.calib.velo_to_image(np.array([[cx, 1.5, 0.4], [cx, -1.5, -1.6]]))[0]
        behind = np.vstack([road, wall])
        uv, _ = self.calib.velo_to_image(behind)
        hidden = (uv[:, 0] >= left) & (uv[:, 0] <= right) & (uv[:, 1] >= top) & (uv[:, 1] <= bottom) & (behind[:, 0] > cx)
        xyz = np.vstack([behind[~hidden], car])
        points = np.hstack([xyz, np.full((len(xyz), 1), 0.5)]).astype(np.float32)

        labels = np.full((160, 480), SKY, np.uint8)
        labels[20:72] = BUILDING  # the wall spans rows 60 − 200·6/30 = 20 to 60 + 200·1.73/30 ≈ 71.5
        labels[72:] = GROUND
        labels[int(top):int(bottom) + 1, int(left):int(right) + 1] = VEHICLE
        labels[:3, :3] = UNLABELLED
        palette = np.array([[200, 30, 30], [90, 90, 90], [30, 160, 30], [150, 110, 80], [120, 170, 240], [20, 20, 200],
                            [0, 0, 0]], np.uint8)
        rng = np.random.default_rng(i)
        image = np.clip(palette[np.minimum(labels, 6)] + rng.normal(0, 6, (160, 480, 3)), 0, 255).astype(np.uint8)
        return Frame(image=image, points=points, calib=self.calib, drive="box-street", index=i, labels=labels)


@pytest.fixture(scope="module")
def model_files(tmp_path_factory):
    """A pLDA fitted on the box street's own superpixels and an untrained FCN, as files."""
    from cqp_env.perception.features import superpixel_features
    from cqp_env.perception.superpixels import slic_superpixels, superpixel_majority

    folder = tmp_path_factory.mktemp("models")
    frame = BoxStreet().frame(0)
    sp, m = slic_superpixels(frame.image, 150)
    gt, _ = superpixel_majority(frame.labels, sp, m, 7, ignore=UNLABELLED)
    X = superpixel_features(frame.image, sp, m)
    PLDA().fit(X[gt >= 0], gt[gt >= 0]).save(folder / "plda.npz")
    ForegroundFCN(seed=0).save(folder / "fcn.npz")
    return folder / "plda.npz", folder / "fcn.npz"


@pytest.fixture(scope="module")
def models(model_files):
    return PerceptionModels.load(*model_files)


# ---------------------------------------------------------------- settings
def test_settings_hash_is_stable_and_follows_every_field():
    base = PerceptionSettings()
    assert base.hash == PerceptionSettings().hash == PerceptionSettings.from_mapping({}).hash
    assert len(base.hash) == 16
    changed = {"n_segments": 800, "cluster_radius": 0.5, "ground_fallback": False, "segment_min_share": 0.6, "seed": 3}
    hashes = {PerceptionSettings(**{k: v}).hash for k, v in changed.items()}
    assert len(hashes) == len(changed) and base.hash not in hashes
    assert PerceptionSettings(n_segments=800.0).n_segments == 800  # integral floats (YAML) accepted


@pytest.mark.parametrize("bad, message", [
    ({"n_segments": 0}, "n_segments must be > 0"),
    ({"n_segments": 1.5}, "n_segments must be an integer"),
    ({"cluster_radius": float("nan")}, "cluster_radius must be a finite number"),
    ({"segment_min_share": 1.5}, "segment_min_share must lie in"),
    ({"ground_fallback": "yes"}, "ground_fallback must be true or false"),
])
def test_settings_reject_bad_values(bad, message):
    with pytest.raises(ValueError, match=message):
        PerceptionSettings(**bad)


def test_settings_from_mapping_names_unknown_keys():
    with pytest.raises(ValueError, match=r"scenario.yaml: unknown perception setting\(s\) \['radius'\]"):
        PerceptionSettings.from_mapping({"radius": 1}, where="scenario.yaml")


# ---------------------------------------------------------------- one frame
def test_prepare_frame_builds_a_consistent_problem(models):
    frame = BoxStreet().frame(0)
    problem = prepare_frame(frame, SMALL, models)
    m = problem.m
    assert problem.superpixels.shape == frame.image.shape[:2] and problem.size.sum() == frame.image.shape[0] * frame.image.shape[1]
    assert set(problem.meta["timings"]) == {"slic", "features", "classifiers", "graph", "laser", "laser_geometry",
                                            "references"}
    assert problem.laser_stats.shape == (m, len(LASER_STATS))
    assert problem.meta["ground_fitted"] and abs(problem.meta["ground_height"] + 1.73) < 0.02
    # ground truth: the majority label of each superpixel, recomputed pixel by pixel
    for k in range(0, m, 15):
        values, counts = np.unique(frame.labels[problem.superpixels == k], return_counts=True)
        keep = values != UNLABELLED
        assert problem.gt[k] == (values[keep][np.argmax(counts[keep])] if keep.any() else -1)
    # laser: the sky is never hit, road superpixels lie on the plane, and the car and the wall are segments
    assert not problem.laser_hit[problem.gt == SKY].any()
    road = problem.gt == GROUND
    assert problem.on_ground[road & problem.laser_hit].mean() > 0.9
    assert problem.n_groups >= 2
    for cls in (VEHICLE, BUILDING):
        groups = problem.group[(problem.gt == cls) & (problem.group >= 0)]
        assert len(groups) and np.bincount(groups).max() >= 0.9 * len(groups)  # one segment holds the class
    car_group = np.bincount(problem.group[(problem.gt == VEHICLE) & (problem.group >= 0)]).argmax()
    assert np.mean(problem.gt[problem.group == car_group] == VEHICLE) > 0.8  # and it is pure
    # laser geometry: the wall is shown as building, the road as ground, and the sky, 11-17° above the
    # horizontal (above the top laser ring), is shown as nothing though no return falls on it
    shown = laser_classes(problem.laser_stats, problem.on_ground)
    wall = (problem.gt == BUILDING) & (problem.laser_stats[:, LASER_STATS.index("nonground")] >= 3)
    assert wall.sum() > 10 and np.mean(shown[wall] == BUILDING) > 0.9
    assert np.mean(shown[road & problem.laser_hit] == GROUND) > 0.9
    sky = problem.gt == SKY
    assert (problem.laser_stats[sky, LASER_STATS.index("returns")] == 0).all() and not (shown[sky] == SKY).any()
    # references are those of the reference module on the problem's own inputs
    assert np.array_equal(problem.agree, agree_labels(problem.plda, problem.fcn, problem.laser_hit, problem.on_ground))
    assert np.array_equal(problem.differ, differ_sets(problem.fcn, problem.laser_hit, problem.on_ground))


def test_prepare_frame_without_a_ground_plane(models):
    frame = BoxStreet().frame(0)
    frame.points[:, 2] += 5.0  # lift everything: no plane at the expected height
    problem = prepare_frame(frame, SMALL, models)
    assert not problem.meta["ground_fitted"] and not problem.on_ground.any()
    from cqp_env.perception.ground import GroundPlaneError

    with pytest.raises(GroundPlaneError, match="box-street#0"):
        prepare_frame(frame, PerceptionSettings(n_segments=150, ground_fallback=False), models)


def test_prepare_frame_without_the_fcn(model_files):
    models = PerceptionModels.load(model_files[0], use_fcn=False)
    problem = prepare_frame(BoxStreet().frame(1), SMALL, models)
    assert np.all(problem.fcn == -1) and np.allclose(problem.unary, problem.plda)
    assert not np.isin(problem.agree, [PEDESTRIAN, VEHICLE]).any()  # S_1 and S_6 need the FCN
    assert models.digest != PerceptionModels.load(*model_files).digest


# ---------------------------------------------------------------- the cache
def _mtimes(paths):
    return [os.stat(p).st_mtime_ns for p in paths]


def test_prepare_source_caches_resumes_and_rebuilds(tmp_path, model_files):
    source = BoxStreet(frames=4)
    plda, fcn = model_files
    paths = prepare_source(source, tmp_path, settings=SMALL, plda_path=plda, fcn_path=fcn, workers=1, progress=False)
    assert [p.name for p in paths] == [f"frame_{i:06d}.npz" for i in range(4)]
    assert paths[0].parent.name == cache_key(source.identity, SMALL, PerceptionModels.load(plda, fcn).digest)
    first = _mtimes(paths)
    prepared = load_prepared(tmp_path)  # the output folder holds one keyed folder
    assert len(prepared) == 4 and [p.meta["position"] for p in prepared] == [0, 1, 2, 3]

    # a second run reuses everything
    assert prepare_source(source, tmp_path, settings=SMALL, plda_path=plda, fcn_path=fcn, workers=1, progress=False) == paths
    assert _mtimes(paths) == first

    # interrupted run: frame 2 never written, frame 1 truncated mid-write, frame 3 another frame's file
    paths[2].unlink()
    paths[1].write_bytes(paths[1].read_bytes()[:200])
    paths[3].write_bytes(paths[0].read_bytes())
    with pytest.raises(ProblemError):
        FrameProblem.load(paths[1])
    with pytest.warns(UserWarning) as caught:
        prepare_source(source, tmp_path, settings=SMALL, plda_path=plda, fcn_path=fcn, workers=1, progress=False)
    rebuilt = sorted(str(w.message).split(":")[0] for w in caught if w.category is UserWarning)
    assert rebuilt == [str(paths[1]), str(paths[3])]
    after = _mtimes(paths)
    assert after[0] == first[0] and all(after[i] != first[i] for i in (1, 2, 3))
    assert [FrameProblem.load(p).meta["position"] for p in paths] == [0, 1, 2, 3]

    # a changed setting goes to a new folder; the old cache stays as it is
    other = prepare_source(source, tmp_path, frames=1, settings=PerceptionSettings(n_segments=120), plda_path=plda,
                           fcn_path=fcn, workers=1, progress=False)
    assert other[0].parent != paths[0].parent and _mtimes(paths) == after
    with pytest.raises(FileNotFoundError, match="exactly one"):
        load_prepared(tmp_path)
    assert len(load_prepared(paths[0].parent)) == 4


class InterruptedStreet(BoxStreet):
    """The box street, interrupted (Ctrl-C) when frame `stop` is read."""

    def __init__(self, frames, stop):
        super().__init__(frames)
        self.stop = stop

    def frame(self, i):
        if i == self.stop:
            raise KeyboardInterrupt
        return super().frame(i)


def test_interrupted_prepare_resumes(tmp_path, model_files):
    plda, fcn = model_files
    with pytest.raises(KeyboardInterrupt):
        prepare_source(InterruptedStreet(4, stop=2), tmp_path, settings=SMALL, plda_path=plda, fcn_path=fcn,
                       workers=1, progress=False)
    (folder,) = tmp_path.iterdir()
    assert sorted(p.name for p in folder.iterdir()) == ["frame_000000.npz", "frame_000001.npz"]  # no manifest yet
    with pytest.raises(FileNotFoundError, match="manifest.json"):
        load_prepared(folder)
    done = _mtimes([frame_path(folder, 0), frame_path(folder, 1)])
    old, fresh = folder / "frame_000002.npzab12.tmp", folder / "frame_000003.npzcd34.tmp"  # killed mid-write
    old.write_bytes(b"PK"), fresh.write_bytes(b"PK")
    os.utime(old, (0, 0))
    paths = prepare_source(BoxStreet(4), tmp_path, settings=SMALL, plda_path=plda, fcn_path=fcn, workers=1,
                           progress=False)
    assert paths[0].parent == folder and _mtimes(paths[:2]) == done  # only frames 2 and 3 were built
    assert not old.exists() and fresh.exists()  # a recent temporary file may belong to a running prepare
    assert [p.meta["index"] for p in load_prepared(folder)] == [0, 1, 2, 3]


def test_prepare_source_in_two_processes_matches_one(tmp_path, model_files):
    source = BoxStreet(frames=2)
    plda, fcn = model_files
    serial = prepare_source(source, tmp_path / "serial", settings=SMALL, plda_path=plda, fcn_path=fcn, workers=1,
                            progress=False)
    parallel = prepare_source(source, tmp_path / "parallel", settings=SMALL, plda_path=plda, fcn_path=fcn, workers=2,
                              progress=False)
    for a, b in zip(serial, parallel):
        pa, pb = FrameProblem.load(a), FrameProblem.load(b)
        for name in ("unary", "edges", "group", "agree", "differ", "gt", "superpixels"):
            assert np.array_equal(getattr(pa, name), getattr(pb, name)), name


def test_load_prepared_reports_missing_frames(tmp_path, model_files):
    plda, fcn = model_files
    paths = prepare_source(BoxStreet(frames=2), tmp_path, settings=SMALL, plda_path=plda, fcn_path=fcn, workers=1,
                           progress=False)
    paths[1].unlink()
    with pytest.raises(FileNotFoundError, match="1 of 2 frame files missing"):
        load_prepared(paths[0].parent)
    with pytest.raises(FileNotFoundError, match="manifest.json"):
        load_prepared(tmp_path / "nowhere")


def test_prepare_source_bad_arguments(tmp_path, model_files):
    plda, fcn = model_files
    with pytest.raises(ValueError, match="frames must lie in 1..2"):
        prepare_source(BoxStreet(frames=2), tmp_path, frames=5, plda_path=plda, fcn_path=fcn)
    with pytest.raises(FileNotFoundError, match="pLDA model file not found"):
        prepare_source(BoxStreet(frames=2), tmp_path, plda_path=tmp_path / "none.npz", fcn_path=fcn)


# ---------------------------------------------------------------- the command
def test_prepare_command_errors(tmp_path, capsys):
    assert cli.main(["prepare", "synthetic:no-such-profile", "--out", str(tmp_path)]) == 2
    assert "no-such-profile" in capsys.readouterr().err
    assert cli.main(["prepare", str(tmp_path), "--out", str(tmp_path), "--set", "radius=1"]) == 2
    assert "unknown perception setting" in capsys.readouterr().err


@pytest.mark.skipif(not KITTI_OBJECT.is_dir(), reason=f"real KITTI sample data not found at {KITTI_OBJECT}")
def test_prepare_command_on_real_kitti_frames(tmp_path, model_files, capsys):
    plda, fcn = model_files
    argv = ["prepare", str(KITTI_OBJECT), "--out", str(tmp_path), "--frames", "1", "--workers", "1", "--quiet",
            "--set", "n_segments=400", "--plda", str(plda), "--fcn", str(fcn)]
    assert cli.main(argv) == 0
    assert "1 frames prepared" in capsys.readouterr().out
    (problem,) = load_prepared(tmp_path)
    assert problem.meta["ground_fitted"] and abs(problem.meta["ground_height"] + 1.73) < 0.1
    assert problem.n_groups >= 3 and problem.gt.max() == -1  # the object benchmark has no pixel labels


def test_prepare_is_bit_reproducible_on_a_simulated_drive(tmp_path):
    """`cqp-env prepare` run twice on the same simulated drive writes the same arrays, ground plane included."""
    spec = "synthetic:urban-traffic?frames=2&seed=4"
    runs = []
    for name in ("first", "second"):
        assert cli.main(["prepare", spec, "--out", str(tmp_path / name), "--workers", "1", "--quiet"]) == 0
        runs.append(load_prepared(next(p.parent for p in (tmp_path / name).rglob("*.npz"))))
    for a, b in zip(*runs):
        assert a.meta["ground_height"] == b.meta["ground_height"]
        for name in ("unary", "edges", "dissim", "group", "laser_hit", "on_ground", "fcn", "agree", "differ", "gt",
                     "superpixels"):
            assert np.array_equal(getattr(a, name), getattr(b, name)), name


def test_a_frame_is_prepared_to_the_same_bits_whatever_blas_threads_the_process_has():
    """pLDA's product at full resolution runs in one BLAS thread inside prepare_frame: a process with two (the local
    pool's default on two cores) and one with one (a Ray task) prepare the same frame to the same bits."""
    from threadpoolctl import threadpool_limits

    from cqp_env.sources.spec import open_source

    frame = open_source("synthetic:drive-0093?frames=1&seed=3000").frame(0)
    models = PerceptionModels.load()
    prepared = []
    for threads in (2, 1):
        with threadpool_limits(limits=threads, user_api="blas"):
            prepared.append(prepare_frame(frame, PerceptionSettings(), models))
    for name in ("plda", "unary", "agree", "laser_stats"):
        np.testing.assert_array_equal(getattr(prepared[0], name), getattr(prepared[1], name), err_msg=name)
