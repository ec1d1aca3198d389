"""The laser references: local shape against closed forms, heights against a known plane, the sky view's field of
view, the laser rules, the reference guard's drop and restore, and the thesis's rule left as it was."""
import json

import numpy as np
import pytest

from cqp_env.core.classes import BUILDING, GROUND, N_CLASSES, SKY, VEGETATION, VEHICLE
from cqp_env.core.problem import LASER_STATS, FrameProblem, ProblemError
from cqp_env.crf import random_problem
from cqp_env.online.env import SegmentationStream, reference_option
from cqp_env.online.reference_guard import ReferenceGuard
from cqp_env.online.run_key import run_key
from cqp_env.perception import cache
from cqp_env.perception.laser_geometry import (cluster_extents, eigen_shape, local_shape, pixel_rays, sky_view,
                                               superpixel_laser_stats)
from cqp_env.perception.references import laser_classes, rule_references
from cqp_env.sources.frame import Calibration

COLUMN = {name: c for c, name in enumerate(LASER_STATS)}
RNG = np.random.default_rng(7)


# ---------------------------------------------------------------------------------------------- local shape
def test_a_plane_has_planarity_one_and_scatter_zero():
    u, v = np.meshgrid(np.linspace(0, 1, 21), np.linspace(0, 1, 21))
    wall = np.stack([np.full(u.size, 5.0), u.ravel(), v.ravel()], axis=1)  # the vertical plane x = 5
    shape = local_shape(wall, neighbours=25, radius=0.3)
    inner = (wall[:, 1] > 0.2) & (wall[:, 1] < 0.8) & (wall[:, 2] > 0.2) & (wall[:, 2] < 0.8)
    linearity, planarity, scatter, verticality = shape[inner].T
    np.testing.assert_allclose(scatter, 0.0, atol=1e-12)
    np.testing.assert_allclose(planarity, 1.0, atol=1e-9)  # a square patch: λ1 = λ2
    np.testing.assert_allclose(verticality, 0.0, atol=1e-9)  # its normal (1, 0, 0) is horizontal
    road = wall[:, [1, 2, 0]]  # the plane z = 5
    np.testing.assert_allclose(local_shape(road, 25, 0.3)[inner, 3], 1.0, atol=1e-9)


def test_an_isotropic_blob_has_scatter_near_one_and_a_line_linearity_one():
    blob = RNG.standard_normal((4000, 3))
    shape = local_shape(blob, neighbours=4000, radius=np.inf)
    assert np.all(shape[:, 2] > 0.9) and np.all(shape[:, 1] < 0.1)
    line = np.outer(np.linspace(0, 2, 50), [0.6, 0.8, 0.0])
    np.testing.assert_allclose(local_shape(line, 10, 1.0)[:, 0], 1.0, atol=1e-9)


def test_eigen_shape_is_the_closed_form_of_a_diagonal_covariance():
    l1, l2, l3 = 4.0, 1.0, 0.5
    shape = eigen_shape(np.diag([l2, l3, l1])[None])  # unsorted on the diagonal: the smallest is along y
    np.testing.assert_allclose(shape[0], [(l1 - l2) / l1, (l2 - l3) / l1, l3 / l1, 0.0])
    assert np.isnan(eigen_shape(np.zeros((1, 3, 3)))).all()


def test_points_without_enough_neighbours_have_no_shape():
    far = np.array([[0.0, 0, 0], [10, 0, 0], [20, 0, 0], [20.1, 0, 0]])
    assert np.isnan(local_shape(far, neighbours=4, radius=0.5, min_neighbours=2)[:2]).all()


# ------------------------------------------------------------------------------------ heights and extents
def test_heights_and_tops_follow_a_known_tilted_plane():
    from cqp_env.perception.ground import GroundPlane

    normal = np.array([0.1, -0.05, 1.0]) / np.linalg.norm([0.1, -0.05, 1.0])
    plane = GroundPlane(normal, 1.7, np.zeros(0, bool), 0.2)
    foot = RNG.uniform(-5, 5, (40, 2))
    on_plane = np.c_[foot, -(plane.offset + foot @ normal[:2]) / normal[2]]  # n·x + d = 0
    lift = RNG.uniform(0.3, 2.5, 40)
    xyz = on_plane + lift[:, None] * normal
    np.testing.assert_allclose(plane.signed_distance(xyz), lift, atol=1e-12)
    superpixels = np.array([[0, 1]])
    sp = np.r_[np.zeros(25, int), np.ones(15, int)]
    stats = superpixel_laser_stats(superpixels, 2, np.zeros(40, int), sp, xyz, np.zeros(40, bool),
                                   np.full(40, -1), plane.signed_distance(xyz), local_shape(xyz, 5, 20.0),
                                   np.array([25, 15]), np.zeros(2))
    np.testing.assert_allclose(stats[:, COLUMN["height"]], [lift[:25].mean(), lift[25:].mean()])
    np.testing.assert_allclose(stats[:, COLUMN["top"]], [lift[:25].max(), lift[25:].max()])
    np.testing.assert_array_equal(stats[:, COLUMN["nonground"]], [25, 15])


def test_cluster_extents_are_a_rotated_boxes_length_width_and_top():
    yaw = np.radians(30)
    along, across = np.meshgrid(np.linspace(-2, 2, 41), np.linspace(-0.9, 0.9, 19))
    rotation = np.array([[np.cos(yaw), -np.sin(yaw)], [np.sin(yaw), np.cos(yaw)]])
    flat = np.c_[along.ravel(), across.ravel()] @ rotation.T + [10, 3]
    height = RNG.uniform(0.2, 1.5, len(flat))
    extents = cluster_extents(np.c_[flat, height - 1.7], height, np.zeros(len(flat), int))
    np.testing.assert_allclose(extents[0], [4.0, 1.8, height.max()], atol=1e-9)


# ----------------------------------------------------------------------------------------------- sky view
def _camera(f=700.0, cx=600.0, cy=180.0):
    """A KITTI-like rig: camera 2 at the Velodyne's origin looking along +x (cam x right, y down, z forward)."""
    velo_to_cam = np.array([[0.0, -1, 0, 0], [0, 0, -1, 0], [1, 0, 0, 0]])
    return Calibration(np.array([[f, 0, cx, 0], [0, f, cy, 0], [0, 0, 1, 0]]), np.eye(3), velo_to_cam)


def test_no_return_votes_sky_only_between_the_horizon_and_the_top_ring():
    f, cy = 700.0, 180.0
    shape = (360, 20)
    rays = pixel_rays(_camera(f, 10.0, cy), shape)
    rows, cols = np.mgrid[0:360, 0:20] + 0.5
    pixel_elevation = np.degrees(np.arctan2(cy - rows, np.hypot(f, cols - 10.0)))
    np.testing.assert_allclose(np.degrees(np.arcsin(rays[..., 2])), pixel_elevation, atol=1e-9)
    superpixels = np.repeat(np.arange(360), 20).reshape(shape).astype(np.int32)  # one superpixel per row
    view = sky_view(rays, superpixels, 360, np.array([0.0, 0, 1]), top_deg=2.0)
    # below the top ring, not down to the flat ground, at every pixel of the row
    expected = ((pixel_elevation <= 2.0) & (pixel_elevation >= 0.0)).all(1)
    np.testing.assert_array_equal(view, expected)
    assert 0 < view.sum() < 30  # a band of about f·tan 2° rows above the horizon
    uphill = np.array([-np.sin(np.radians(1)), 0, np.cos(np.radians(1))])  # ground rising ahead by 1°: horizon at +1°
    later = sky_view(rays, superpixels, 360, uphill, top_deg=2.0)
    np.testing.assert_array_equal(later, ((pixel_elevation <= 2.0) & (pixel_elevation >= 1.0 + 1e-9)).all(1))
    assert later.sum() < view.sum() and not (later & ~view).any()
    # a superpixel straddling the top ring is not in view: one of its pixels looks above it
    straddling = superpixels.copy()
    top_row = int(np.flatnonzero(expected)[0])
    straddling[top_row - 1] = top_row
    assert not sky_view(rays, straddling, 360, np.array([0.0, 0, 1]), 2.0)[top_row]



def test_sky_view_is_the_bincount_one_on_a_kitti_camera():
    """sky_view as it was: the inside pixels counted by a weighted np.bincount against the sizes (superpixel 7
    has no pixel: in view, as there)."""
    shape = (120, 300)
    rays = pixel_rays(_camera(700.0, 150.0, 20.0), shape)
    superpixels = np.random.default_rng(4).integers(0, 40, (12, 30)).repeat(10, 0).repeat(10, 1).astype(np.int32)
    superpixels[superpixels == 7] = 8
    for normal in (np.array([0.0, 0, 1]), np.array([-np.sin(0.05), 0, np.cos(0.05)])):
        inside = (rays[..., 2] <= np.sin(np.radians(2.0))) & (rays @ normal >= 0)
        sizes = np.bincount(superpixels.ravel(), minlength=40)
        expected = np.bincount(superpixels.ravel(), weights=inside.ravel(), minlength=40) == sizes
        assert 0 < expected.sum() < 40
        np.testing.assert_array_equal(sky_view(rays, superpixels, 40, normal, 2.0), expected)

# ----------------------------------------------------------------------------------------------- the rules
def _stats(rows):
    """laser_stats with the given columns per superpixel (others NaN)."""
    stats = np.full((len(rows), len(LASER_STATS)), np.nan)
    for k, row in enumerate(rows):
        for name, value in row.items():
            stats[k, COLUMN[name]] = value
    return stats


SHOWN = [  # (stats of one superpixel, on the ground plane, the class the laser shows)
    ({"returns": 40, "sky_view": 0, "nonground": 2}, True, GROUND),
    ({"returns": 0, "sky_view": 1, "nonground": 0}, False, SKY),
    ({"returns": 0, "sky_view": 0, "nonground": 0}, False, -1),  # above the top ring: not sky
    ({"returns": 30, "sky_view": 0, "nonground": 30, "height": 2.5, "top": 3.0, "scatter": 0.06,
      "verticality": 0.3}, False, VEGETATION),
    ({"returns": 30, "sky_view": 0, "nonground": 30, "height": 1.5, "top": 2.2, "scatter": 0.002,
      "verticality": 0.02}, False, BUILDING),
    ({"returns": 30, "sky_view": 0, "nonground": 30, "height": 0.8, "top": 1.4, "scatter": 0.002,
      "verticality": 0.02, "cluster_length": 4.2, "cluster_top": 1.5}, False, VEHICLE),
    ({"returns": 2, "sky_view": 0, "nonground": 2, "height": 2.5, "top": 3.0, "scatter": 0.06}, False, -1),
]


def test_laser_classes_follow_the_geometry():
    stats = _stats([row for row, _, _ in SHOWN])
    np.testing.assert_array_equal(laser_classes(stats, np.array([g for _, g, _ in SHOWN])),
                                  [c for _, _, c in SHOWN])


def _frame_problem(m=len(SHOWN), plda_class=VEGETATION):
    plda = np.full((m, N_CLASSES), 0.01)
    plda[:, plda_class] = 1 - 0.01 * (N_CLASSES - 1)
    on_ground = np.array([g for _, g, _ in SHOWN])
    hit = np.array([row["returns"] > 0 for row, _, _ in SHOWN])
    from cqp_env.perception.references import agree_labels, differ_sets

    fcn = np.full(m, -1)
    return FrameProblem(unary=plda, edges=np.zeros((0, 2)), dissim=np.zeros(0), group=np.full(m, -1),
                        laser_hit=hit, on_ground=on_ground, fcn=fcn, plda=plda,
                        agree=agree_labels(plda, fcn, hit, on_ground), differ=differ_sets(fcn, hit, on_ground),
                        gt=np.full(m, -1), size=np.full(m, 10), laser_stats=_stats([row for row, _, _ in SHOWN]))


def test_the_laser_rules_replace_pldas_argmax_by_the_geometry():
    problem = _frame_problem()
    np.testing.assert_array_equal(rule_references(problem, "thesis")[0], problem.agree)
    assert (problem.agree == VEGETATION).all()  # S_vegetation of Eq. 4.6 is pLDA's argmax alone
    laser, differ = rule_references(problem, "laser")
    np.testing.assert_array_equal(laser, [c if c != VEHICLE else -1 for _, _, c in SHOWN])  # vehicles stay the FCN's
    assert not differ[5, VEHICLE] and differ[0, VEHICLE]  # a vehicle-sized cluster is not "not vehicle"
    both, _ = rule_references(problem, "laser-plda")
    np.testing.assert_array_equal(both, np.where(np.array([c for _, _, c in SHOWN]) == VEGETATION, VEGETATION, -1))
    with pytest.raises(ValueError, match="laser statistics"):
        rule_references(random_problem(20, seed=0), "laser")
    with pytest.raises(ValueError, match="unknown rule"):
        rule_references(problem, "lidar")


def test_laser_stats_round_trip_and_are_validated(tmp_path):
    problem = _frame_problem()
    again = FrameProblem.load(problem.save(tmp_path / "p.npz"))
    np.testing.assert_array_equal(again.laser_stats, problem.laser_stats)
    assert FrameProblem.load(random_problem(20, seed=1).save(tmp_path / "r.npz")).laser_stats is None
    stats = problem.laser_stats.copy()
    stats[0, 0] = np.inf
    with pytest.raises(ProblemError, match="laser_stats"):
        FrameProblem(**{**vars(problem), "laser_stats": stats})


# ----------------------------------------------------------------------------------------------- the guard
def test_the_guard_drops_a_set_while_the_laser_contradicts_it_and_restores_it_after():
    guard = ReferenceGuard(window=2, drop=0.5, restore=0.3, min_witnessed=10)
    agree = np.full(20, VEGETATION)
    size = np.ones(20)

    def frame(contradicted):  # 20 vegetation references witnessed, `contradicted` of them shown as building
        return agree, np.r_[np.full(contradicted, BUILDING), np.full(20 - contradicted, VEGETATION)], size

    states = [bool(guard.observe(*frame(k))[VEGETATION]) for k in (2, 16, 16, 8, 4, 2, 18)]
    # drift over the last two frames: 0.1, 0.45, 0.8, 0.6, 0.3, 0.15, 0.5
    assert states == [False, False, True, True, True, False, False]
    np.testing.assert_allclose(guard.drift()[VEGETATION], 0.5)
    dropped = guard.apply(np.array([VEGETATION, GROUND, -1]))
    np.testing.assert_array_equal(dropped, [VEGETATION, GROUND, -1])
    guard.observe(*frame(20))
    np.testing.assert_array_equal(guard.apply(np.array([VEGETATION, GROUND, -1])), [-1, GROUND, -1])
    assert guard.dropped_names() == ["vegetation"]
    few = ReferenceGuard(window=1, min_witnessed=30)
    assert not few.observe(*frame(20)).any()  # 20 witnessed superpixels are too few to decide
    grass = ReferenceGuard(window=1, min_witnessed=1)
    grass.observe(agree, np.full(20, GROUND), size)  # ground under vegetation neither confirms nor contradicts it
    assert np.isnan(grass.drift()[VEGETATION]) and not grass.dropped.any()


def test_the_reference_option_names_a_rule_and_an_optional_guard():
    assert reference_option("thesis") == ("thesis", False) and reference_option("laser+guard") == ("laser", True)
    for bad in ("laser+", "laser+guards", "plda", 3):
        with pytest.raises(ValueError, match="references must be one of"):
            reference_option(bad)


# --------------------------------------------------------------------------------- the env and the run key
@pytest.fixture
def prepared(tmp_path):
    """A prepared folder of random problems with laser statistics that contradict their building references."""
    folder = tmp_path / "prepared"
    folder.mkdir()
    for i in range(4):
        problem = random_problem(300, seed=i)
        stats = np.full((problem.m, len(LASER_STATS)), np.nan)
        stats[:, COLUMN["returns"]], stats[:, COLUMN["sky_view"]] = 5, 0
        problem.on_ground = problem.agree == BUILDING  # the laser sees ground under every building reference
        problem.laser_stats = stats
        problem.meta.update(position=i, settings_hash="h")
        problem.save(cache.frame_path(folder, i))
    (folder / cache.MANIFEST).write_text(json.dumps({"frames": 4, "has_scans": True}))
    return {"name": "p", "env": {"B": 2}, "segments": [{"name": "s", "source": f"prepared:{folder}", "frames": 4}]}


def _trajectory(env):
    obs, info = env.reset(seed=0)
    losses, dropped = [float(obs["loss"][0])], [info.get("references_dropped")]
    done = False
    while not done:
        obs, _, done, _, info = env.step(np.full(21, 0.01))
        losses.append(float(obs["loss"][0]))
        dropped.append(info.get("references_dropped"))
    return losses, dropped


def test_the_default_path_is_the_thesis_rule_and_keeps_its_run_key(prepared):
    default, thesis = SegmentationStream(prepared), SegmentationStream(prepared, references="thesis")
    assert _trajectory(default) == _trajectory(thesis)
    assert _trajectory(default)[1] == [None] * len(_trajectory(default)[1])
    key = run_key(default, "frozen", 0)
    assert "references" not in key["fields"] and key == run_key(thesis, "frozen", 0)
    guarded = SegmentationStream(prepared, references="thesis+guard")
    assert run_key(guarded, "frozen", 0)["fields"]["references"] == "thesis+guard"
    assert run_key(guarded, "frozen", 0)["digest"] != key["digest"]


def test_the_guard_drops_building_references_the_laser_contradicts(prepared):
    losses, dropped = _trajectory(SegmentationStream(prepared, references="thesis+guard"))
    assert all(names == ["building"] for names in dropped)
    assert losses != _trajectory(SegmentationStream(prepared))[0]


def test_option_quality_scores_the_references_each_option_gives(prepared):
    from cqp_env.core.metrics import class_weights
    from cqp_env.signal_quality import option_quality, reference_quality

    folder = prepared["segments"][0]["source"].removeprefix("prepared:")
    problems = [FrameProblem.load(cache.frame_path(folder, i)) for i in range(4)]
    thesis = option_quality(prepared, "thesis")["s"]
    assert json.dumps(thesis) == json.dumps(reference_quality(problems, [class_weights(p) for p in problems]))  # NaN too
    guarded = option_quality(prepared, "thesis+guard")["s"]
    assert thesis["classes"]["building"]["share"] > 0 and guarded["classes"]["building"]["share"] == 0
    assert guarded["area_share"] < thesis["area_share"]
