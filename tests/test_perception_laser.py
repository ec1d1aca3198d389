"""Laser side of perception: ground plane, Euclidean clusters, projection, superpixel association, reference sets."""
from pathlib import Path

import numpy as np
import pytest
from scipy.cluster.hierarchy import fcluster, linkage
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from cqp_env.core.classes import BUILDING, CLASS_NAMES, GROUND, N_CLASSES, PEDESTRIAN, SKY, UNKNOWN, VEGETATION, VEHICLE
from cqp_env.perception.association import associate_superpixels
from cqp_env.perception.clusters import euclidean_clusters
from cqp_env.perception.ground import GroundPlaneError, fit_ground_plane, nominal_ground_plane
from cqp_env.perception.projection import project_to_image
from cqp_env.perception.references import agree_labels, agree_sets, differ_sets
from cqp_env.sources.frame import Calibration
from cqp_env.sources.kitti import ObjectDataset

KITTI_OBJECT = Path(__file__).resolve().parents[1] / ".." / "shared" / "data" / "kitti_object" / "training"
needs_kitti = pytest.mark.skipif(not KITTI_OBJECT.is_dir(), reason=f"real KITTI sample data not found at {KITTI_OBJECT}")
IMAGE_SHAPE = (375, 1242)


# ---------------------------------------------------------------- real KITTI object frames
@pytest.fixture(scope="module")
def kitti_frames():
    """(scan, calibration, object labels, ground plane) of the three real KITTI object frames."""
    data = ObjectDataset(KITTI_OBJECT.parent)
    frames = []
    for i in range(len(data)):
        frame = data.frame(i)
        frames.append((frame.points, frame.calib, data.labels(i), fit_ground_plane(frame.points), frame.image.shape))
    return frames


@needs_kitti
def test_ground_plane_height_on_real_scans(kitti_frames):
    for scan, _, _, plane, _ in kitti_frames:
        assert abs(plane.height - -1.73) < 0.1, plane.height
        assert plane.tilt_deg < 3
        assert 0.3 < plane.inliers.mean() < 0.7
        # the road points really are on it: the inliers' heights are within the RANSAC distance
        assert np.abs(plane.signed_distance(scan[plane.inliers])).max() < plane.distance


@needs_kitti
def test_ground_plane_is_bit_reproducible_across_calls_and_threads(kitti_frames):
    """The same scan and seed give the same plane to the last bit, in one thread or in several at once."""
    from concurrent.futures import ThreadPoolExecutor

    scan = kitti_frames[1][0]
    first = fit_ground_plane(scan)
    with ThreadPoolExecutor(4) as pool:
        planes = list(pool.map(lambda _: fit_ground_plane(scan), range(8)))
    for plane in planes:
        assert np.array_equal(plane.normal, first.normal) and plane.offset == first.offset
        assert np.array_equal(plane.inliers, first.inliers)
    assert fit_ground_plane(scan, seed=1).offset != first.offset  # the seed does decide the sample


@needs_kitti
def test_points_in_3d_boxes_project_into_their_2d_boxes(kitti_frames):
    for scan, calib, boxes, _, shape in kitti_frames:
        for box in boxes:
            proj = project_to_image(calib, scan[box.contains(scan, calib)], shape)
            if len(proj) < 10:
                continue
            left, top, right, bottom = box.bbox
            within = (proj.col >= left - 3) & (proj.col <= right + 3) & (proj.row >= top - 3) & (proj.row <= bottom + 3)
            assert within.mean() > 0.95, (box.type, within.mean())


def _check_boxes_and_clusters(scan, calib, boxes, plane, labels, selected):
    """Objects within 40 m with ≥ 150 non-ground points are mostly one cluster; no cluster holds most of two boxes."""
    checked = 0
    owners = []
    for box in boxes:
        inside = box.contains(scan, calib) & ~plane.inliers & selected
        if not inside.any():
            continue
        ids, counts = np.unique(labels[inside], return_counts=True)
        owners.append(ids[(counts > 0.5 * inside.sum()) & (ids >= 0)])
        if box.type in ("Car", "Pedestrian", "Cyclist") and np.linalg.norm(box.location) < 40 and inside.sum() >= 150:
            checked += 1
            assert ids[np.argmax(counts)] >= 0 and counts.max() >= 0.8 * inside.sum(), (box.type, dict(zip(ids, counts)))
    owned = np.concatenate(owners) if owners else np.zeros(0)
    assert len(owned) == len(np.unique(owned)), "a cluster holds the majority of two labelled objects"
    return checked


@needs_kitti
def test_clusters_cover_labelled_objects_fov_cropped(kitti_frames):
    checked = 0
    for scan, calib, boxes, plane, shape in kitti_frames:
        fov = np.zeros(len(scan), bool)
        fov[project_to_image(calib, scan, shape).index] = True
        selected = fov & ~plane.inliers
        labels = np.full(len(scan), -1)
        labels[selected] = euclidean_clusters(scan[selected], radius=0.4, min_points=150)
        checked += _check_boxes_and_clusters(scan, calib, boxes, plane, labels, selected)
    assert checked >= 1  # 000000's pedestrian (the other objects are farther or have < 150 points)


@needs_kitti
def test_clusters_cover_labelled_objects_whole_scan(kitti_frames):
    """The clustering takes any scan, here all directions within 45 m (not cropped to the camera)."""
    scan, calib, boxes, plane, _ = kitti_frames[0]
    selected = ~plane.inliers & (np.linalg.norm(scan[:, :2], axis=1) < 45)
    labels = np.full(len(scan), -1)
    labels[selected] = euclidean_clusters(scan[selected], radius=0.4, min_points=150)
    assert labels.max() >= 10  # many objects all around
    assert _check_boxes_and_clusters(scan, calib, boxes, plane, labels, selected) == 1


@needs_kitti
def test_pedestrian_segment_superpixels_lie_in_its_2d_box():
    """Real frame 000000: the superpixels constrained together with the pedestrian's laser cluster are inside
    KITTI's 2D box of the pedestrian (projection + association on real calibration and SLIC)."""
    from cqp_env.perception.pipeline import PerceptionSettings, laser_constraints
    from cqp_env.perception.superpixels import slic_superpixels

    data = ObjectDataset(KITTI_OBJECT.parent)
    frame, (pedestrian,) = data.frame(0), [b for b in data.labels(0) if b.type == "Pedestrian"]
    superpixels, m = slic_superpixels(frame.image, 1600)
    laser = laser_constraints(frame, superpixels, m, PerceptionSettings())
    inside = pedestrian.contains(laser.points, frame.calib)[laser.projection.index]
    cluster = np.bincount(laser.cluster[inside & (laser.cluster >= 0)]).argmax()
    hit = superpixels[laser.projection.row[laser.cluster == cluster], laser.projection.col[laser.cluster == cluster]]
    groups = laser.association.group[hit]
    members = laser.association.group == np.bincount(groups[groups >= 0]).argmax()
    assert members.sum() >= 5
    left, top, right, bottom = pedestrian.bbox
    rows, cols = np.nonzero(members[superpixels])
    within = (cols >= left - 5) & (cols <= right + 5) & (rows >= top - 5) & (rows <= bottom + 5)
    assert within.mean() > 0.9


# ---------------------------------------------------------------- ground plane on constructed scans
def _plane_points(rng, n, origin, u, v, extent):
    a, b = rng.uniform(-extent, extent, (2, n))
    return origin + a[:, None] * u + b[:, None] * v + rng.normal(0, 0.02, (n, 3))


def test_ground_plane_rejects_a_larger_wall():
    rng = np.random.default_rng(0)
    ex, ey, ez = np.eye(3)
    ground = _plane_points(rng, 3000, np.array([0, 0, -1.7]), ex, ey, 20)
    wall = _plane_points(rng, 6000, np.array([0, 5, 0]), ex, ez, 10)
    scan = np.vstack([wall, ground])
    with pytest.raises(GroundPlaneError):  # the largest plane is the wall
        fit_ground_plane(scan, seed=1, max_attempts=1)
    plane = fit_ground_plane(scan, seed=1)
    assert abs(plane.height - -1.7) < 0.02 and plane.tilt_deg < 1
    assert plane.inliers[6000:].mean() > 0.99 and plane.inliers[:6000].mean() < 0.05


def test_ground_plane_error_and_nominal_fallback():
    rng = np.random.default_rng(0)
    ex, ey, ez = np.eye(3)
    wall = _plane_points(rng, 2000, np.array([0, 5, 0]), ex, ez, 10)
    roof = _plane_points(rng, 2000, np.array([0, 0, 3.0]), ex, ey, 10)  # horizontal, but at the wrong height
    with pytest.raises(GroundPlaneError, match="rejected planes"):
        fit_ground_plane(np.vstack([wall, roof]))
    nominal = nominal_ground_plane(np.vstack([wall, roof]), expected_height=3.0)
    assert not nominal.fitted and nominal.height == 3.0 and nominal.inliers[2000:].mean() > 0.99
    with pytest.raises(ValueError, match="distance"):
        fit_ground_plane(roof, distance=0)


# ---------------------------------------------------------------- clusters against single linkage
def test_clusters_match_scipy_single_linkage():
    rng = np.random.default_rng(3)
    centres = rng.uniform(-10, 10, (12, 3))
    xyz = np.vstack([c + rng.normal(0, 0.3, (int(n), 3)) for c, n in zip(centres, rng.integers(5, 80, 12))])
    radius, min_points = 0.5, 20
    ours = euclidean_clusters(xyz, radius=radius, min_points=min_points)
    reference = fcluster(linkage(xyz, "single"), t=radius, criterion="distance")
    sizes = np.bincount(reference)[reference]
    assert np.array_equal(ours >= 0, sizes >= min_points)
    kept = ours >= 0
    # same partition: a bijection between our ids and scipy's on the kept points
    pairs = np.unique(np.stack([ours[kept], reference[kept]], 1), axis=0)
    assert len(pairs) == len(np.unique(ours[kept])) == len(np.unique(reference[kept]))
    # ids are 0..K-1, largest first
    counts = np.bincount(ours[kept])
    assert np.all(np.diff(counts) <= 0)


def kdtree_clusters(xyz, radius, min_points):
    """euclidean_clusters as it was: cKDTree pairs and scipy's connected components, ids by size then by first point."""
    pairs = cKDTree(xyz).query_pairs(radius, output_type="ndarray")
    graph = coo_matrix((np.ones(len(pairs), np.int8), (pairs[:, 0], pairs[:, 1])), shape=(len(xyz),) * 2).tocsr()
    _, component = connected_components(graph, directed=True, connection="weak")
    counts = np.bincount(component)
    by_size = np.lexsort((np.arange(len(counts)), -counts))  # larger first, then lower component id
    large = by_size[counts[by_size] >= min_points]
    ids = np.full(len(counts), -1, dtype=np.int64)
    ids[large] = np.arange(len(large))
    return ids[component]


def test_clusters_are_the_kdtree_ones_on_scans():
    """Identical ids to the cKDTree form on a simulated scan, on a lattice whose neighbours lie at exactly the
    radius, and on a real scan when ../shared/data has one."""
    from cqp_env.sources.synthetic import SyntheticDrive

    clouds = [SyntheticDrive("urban-traffic", seed=4, horizontal_resolution_deg=0.7).frame(3).points[:, :3]]
    lattice = np.stack(np.meshgrid(*[np.arange(12) * 0.4] * 3, indexing="ij"), -1).reshape(-1, 3)
    clouds.append(np.vstack([lattice[::3], lattice[1::3] + 1e-9]))
    if KITTI_OBJECT.is_dir():
        clouds.append(ObjectDataset(KITTI_OBJECT.parent).frame(0).points[:, :3])
    for cloud in clouds:
        cloud = np.asarray(cloud, np.float64)
        for radius, min_points in ((0.4, 150), (0.4, 1), (0.25, 10)):
            np.testing.assert_array_equal(euclidean_clusters(cloud, radius, min_points),
                                          kdtree_clusters(cloud, radius, min_points))


def test_clusters_bad_input():
    with pytest.raises(ValueError, match="radius"):
        euclidean_clusters(np.zeros((4, 3)), radius=-1)
    with pytest.raises(ValueError, match="N×3"):
        euclidean_clusters(np.zeros(4))
    assert euclidean_clusters(np.zeros((0, 3))).shape == (0,)


# ---------------------------------------------------------------- projection and association
def test_projection_drops_points_behind_or_outside():
    calib = Calibration(np.array([[700.0, 0, 600, 0], [0, 700, 180, 0], [0, 0, 1, 0]]), np.eye(3),
                        np.array([[0.0, -1, 0, 0], [0, 0, -1, 0], [1, 0, 0, 0]]))  # velo x forward → cam z
    xyz = np.array([[10.0, 0, 0], [-10, 0, 0], [10, 100, 0], [10, -1, -1]])
    proj = project_to_image(calib, xyz, IMAGE_SHAPE)
    assert proj.index.tolist() == [0, 3]
    assert (proj.col.tolist(), proj.row.tolist()) == ([600, 670], [180, 250])
    assert np.allclose(proj.depth, 10)


def _naive_association(sp, points_sp, ground, cluster, m, min_points, min_share):
    """Per-superpixel loop written straight from the rules, to hold the vectorised version to."""
    hit, on_ground, owner = np.zeros(m, bool), np.zeros(m, bool), np.full(m, -1)
    for k in range(m):
        mine = points_sp == k
        hit[k] = mine.any()
        on_ground[k] = hit[k] and ground[mine].sum() > mine.sum() / 2
        ids, counts = np.unique(cluster[mine & (cluster >= 0)], return_counts=True)
        if len(ids) and counts.max() >= min_points and counts.max() >= min_share * mine.sum():
            owner[k] = ids[np.argmax(counts)]
    return hit, on_ground, owner


def test_association_matches_the_rules():
    rng = np.random.default_rng(5)
    superpixels = np.repeat(np.arange(40), 25).reshape(20, 50)  # 40 superpixels
    n = 600
    row, col = rng.integers(0, 20, n), rng.integers(0, 50, n)
    ground = rng.random(n) < 0.3
    cluster = np.where(rng.random(n) < 0.6, rng.integers(0, 6, n) * 2 + 1, -1)  # sparse ids 1, 3, ...
    assoc = associate_superpixels(superpixels, 40, row, col, ground, cluster, min_points=3, min_share=0.3)
    hit, on_ground, owner = _naive_association(superpixels.ravel(), superpixels[row, col], ground, cluster, 40, 3, 0.3)
    assert np.array_equal(assoc.laser_hit, hit) and np.array_equal(assoc.on_ground, on_ground)
    assert np.array_equal(assoc.group >= 0, owner >= 0)
    # the renumbering is a bijection preserving order of cluster ids, and leaves no gaps
    used = owner[owner >= 0]
    assert np.array_equal(assoc.group[owner >= 0], np.searchsorted(np.unique(used), used))
    assert np.array_equal(np.unique(assoc.group[assoc.group >= 0]), np.arange(len(np.unique(used))))


def test_association_ties_and_thresholds():
    superpixels = np.array([[0, 0, 1, 1]])
    # superpixel 0: two points of cluster 4 and one of 7 → owned by 4; superpixel 1: 1 + 1 points → share 0.5
    row = np.zeros(5, int)
    col = np.array([0, 1, 1, 2, 3])
    cluster = np.array([4, 4, 7, 7, -1])
    ground = np.array([False, False, False, False, True])
    assoc = associate_superpixels(superpixels, 2, row, col, ground, cluster, min_points=2, min_share=0.5)
    assert assoc.group.tolist() == [0, -1]  # superpixel 1 has only 1 point of cluster 7
    assert assoc.points.tolist() == [3, 2] and assoc.on_ground.tolist() == [False, False]
    with pytest.raises(ValueError, match="min_share"):
        associate_superpixels(superpixels, 2, row, col, ground, cluster, min_share=0)


# ---------------------------------------------------------------- reference sets (Eq. 4.6, 4.7)
def test_reference_sets_follow_the_equations_node_by_node():
    rng = np.random.default_rng(7)
    m = 400
    plda = rng.dirichlet(np.ones(N_CLASSES), m)
    fcn = rng.choice([-1, PEDESTRIAN, VEHICLE], m)
    hit = rng.random(m) < 0.6
    ground = hit & (rng.random(m) < 0.4)
    sets, differ = agree_sets(plda, fcn, hit, ground), differ_sets(fcn, hit, ground)
    labels = agree_labels(plda, fcn, hit, ground)
    for k in range(m):
        phi = int(np.argmax(plda[k]))
        expected = {
            PEDESTRIAN: fcn[k] == PEDESTRIAN and hit[k] and not ground[k],
            GROUND: phi == GROUND and ground[k],
            VEGETATION: phi == VEGETATION,
            BUILDING: phi == BUILDING and hit[k] and not ground[k],  # f(y^4) is never 1
            SKY: phi == SKY and not hit[k],  # f(y^5) is never 1
            VEHICLE: fcn[k] == VEHICLE and hit[k] and not ground[k],
            UNKNOWN: False,
        }
        assert sets[k].tolist() == [expected[p] for p in range(N_CLASSES)]
        members = [p for p in range(N_CLASSES) if expected[p]]
        assert labels[k] == (members[0] if len(members) == 1 else -1)
        assert differ[k].tolist() == [fcn[k] != PEDESTRIAN, hit[k] and not ground[k], False, False, bool(hit[k]),
                                      fcn[k] != VEHICLE, False]
    # agree and differ never contradict each other, and some nodes are dropped by the tie rule
    assert not np.any(differ[np.arange(m)[labels >= 0], labels[labels >= 0]])
    assert np.any(sets.sum(1) > 1)


# ---------------------------------------------------------------- simulated drives against their ground truth
@pytest.fixture(scope="module")
def simulated_frames():
    synthetic = pytest.importorskip("cqp_env.sources.synthetic", reason="the simulated world is not installed")
    return [synthetic.SyntheticDrive(profile, seed=1, horizontal_resolution_deg=0.35).frame(3)
            for profile in ("drive-0093", "drive-0071")]


def _group_purity(group, gt, size):
    """Size-weighted share of constrained, labelled superpixels whose gt is their group's majority class."""
    keep = (group >= 0) & (gt >= 0)
    weights = np.zeros((group.max() + 1, N_CLASSES))
    np.add.at(weights, (group[keep], gt[keep]), size[keep])
    return weights.max(1).sum() / weights.sum()


def test_simulated_laser_segments_are_pure(simulated_frames):
    """Laser clusters and superpixel groups mostly hold one class. In drive_0071's pedestrian zone people walk under
    street trees whose crowns reach the facades, so one cluster can join them (frame 3 of world 1: cluster purity 0.76,
    group purity 0.72), as on real KITTI scans (group purity 0.80 on the SemanticKITTI scans,
    docs/results/2026-12-18-world-calibration.md)."""
    from cqp_env.perception.pipeline import PerceptionSettings, laser_constraints
    from cqp_env.perception.superpixels import slic_superpixels, superpixel_majority, superpixel_sizes

    for frame, purity in zip(simulated_frames, ((0.95, 0.9), (0.7, 0.65))):
        superpixels, m = slic_superpixels(frame.image, 1600)
        laser = laser_constraints(frame, superpixels, m, PerceptionSettings())
        labels = frame.point_labels[np.linalg.norm(frame.points[:, :3], axis=1) <= 80.0]
        assert abs(laser.plane.height - -1.73) < 0.1
        assert laser.plane.inliers[labels == GROUND].mean() > 0.98  # the road is on the plane
        # clusters of laser points: almost every point has its cluster's majority class
        projected = labels[laser.projection.index]
        clustered = laser.cluster >= 0
        counts = np.zeros((laser.cluster.max() + 1, N_CLASSES))
        np.add.at(counts, (laser.cluster[clustered], projected[clustered]), 1)
        assert len(counts) >= 2 and counts.max(1).sum() / counts.sum() > purity[0]
        # superpixel groups: members share the group's majority ground-truth class
        gt, _ = superpixel_majority(frame.labels, superpixels, m, N_CLASSES, ignore=255)
        assert _group_purity(laser.association.group, gt, superpixel_sizes(superpixels, m)) > purity[1]
        # the sky is (almost) never hit: a mostly-sky superpixel may hold the edge of an object below it
        assert not laser.association.on_ground[gt == SKY].any() and laser.association.laser_hit[gt == SKY].mean() < 0.03


def test_simulated_reference_labels_with_the_shipped_models(simulated_frames):
    """S_agree is mostly right on both frames. On drive_0093's stand-in, recorded the day the classifiers were
    trained for, its pLDA + laser sets (ground, vegetation, building, sky) are right per class; on drive_0071's,
    another day in other light, the pLDA-led vegetation and sky sets are not (58 % and 63 % measured): the
    shift reaches the self-supervision too (S_agree right on 0.74 of drive_0071's superpixels since the stand-ins got
    their street trees, against 0.8 or more before). The FCN sets (pedestrian, vehicle) are as good as the shipped FCN
    allows: the laser conditions of Eq. 4.6c/h make them more precise than the FCN's votes alone."""
    from cqp_env.perception import fcn, plda
    from cqp_env.perception.pipeline import PerceptionModels, PerceptionSettings, prepare_frame

    if not plda.PRETRAINED_PATH.is_file():
        pytest.skip(f"shipped pLDA model not found at {plda.PRETRAINED_PATH}; run `cqp-env train --install`")
    models = PerceptionModels.load(use_fcn=fcn.PRETRAINED_PATH.is_file())  # without the FCN: S_1, S_6 empty
    correct, pixels = 0, 0
    for frame, training_day in zip(simulated_frames, (True, False)):
        problem = prepare_frame(frame, PerceptionSettings(), models)
        labelled = problem.gt >= 0
        ref = (problem.agree >= 0) & labelled
        agree, truth = problem.agree[ref], problem.gt[ref]
        assert len(agree) > 200 and np.mean(agree == truth) > (0.8 if training_day else 0.7), frame.drive
        if training_day:
            for p in (GROUND, VEGETATION, BUILDING, SKY):
                if np.sum(agree == p) >= 20:
                    assert np.mean(truth[agree == p] == p) > 0.75, CLASS_NAMES[p]
        votes, voted_truth = problem.fcn[(problem.fcn >= 0) & labelled], problem.gt[(problem.fcn >= 0) & labelled]
        for p in (PEDESTRIAN, VEHICLE):
            if np.sum(agree == p) >= 30 and np.sum(votes == p) >= 30:
                assert np.mean(truth[agree == p] == p) >= np.mean(voted_truth[votes == p] == p), CLASS_NAMES[p]
        correct += problem.size[labelled & (problem.plda.argmax(1) == problem.gt)].sum()
        pixels += problem.size[labelled].sum()
        # "not p" statements from the laser alone: a laser-hit superpixel is not sky, off-plane ones not ground
        hit = problem.laser_hit & labelled
        assert np.mean(problem.gt[hit] != SKY) > 0.97
        assert np.mean(problem.gt[hit & ~problem.on_ground] != GROUND) > 0.95
    assert correct / pixels > 3 / N_CLASSES  # pLDA argmax: far better than the 1/7 of guessing


@needs_kitti
def test_prepare_frame_laser_side_jobs_match_the_serial_laser_side():
    """prepare_frame's laser side in side jobs (ground, then clusters and local shape beside each other) gives the
    laser_scan, association and laser_stats of the serial laser_constraints and laser_geometry, bit for bit."""
    from cqp_env.perception.pipeline import (PerceptionModels, PerceptionSettings, laser_constraints, laser_geometry,
                                             prepare_frame)

    frame, settings = ObjectDataset(KITTI_OBJECT.parent).frame(0), PerceptionSettings()
    problem = prepare_frame(frame, settings, PerceptionModels.load(use_fcn=False))
    laser = laser_constraints(frame, problem.superpixels, problem.m, settings)
    stats = laser_geometry(frame, problem.superpixels, problem.m, settings, laser)
    np.testing.assert_array_equal(problem.laser_stats, stats)
    for field in ("group", "laser_hit", "on_ground"):
        np.testing.assert_array_equal(getattr(problem, field), getattr(laser.association, field))
    assert problem.meta["laser_clusters"] == laser.cluster.max() + 1
