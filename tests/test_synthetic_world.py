"""The simulated KITTI world: profiles, the rig against KITTI's real calibration, laser/camera agreement,
ring structure, road height, determinism, motion between frames, and how profiles differ."""
from pathlib import Path

import cv2
import numpy as np
import pytest
from scipy.spatial import cKDTree

from cqp_env.core.classes import BUILDING, GROUND, PEDESTRIAN, SKY, VEGETATION, VEHICLE
from cqp_env.sources.synthetic import ProfileError, SyntheticDrive, available_profiles, load_profile
from cqp_env.sources.synthetic.meshes import MeshBuilder, quad
from cqp_env.sources.synthetic.sensors import (IMAGE_HEIGHT, IMAGE_WIDTH, VELODYNE_HEIGHT, beam_elevations_deg,
                                               camera_rays, lidar_columns, lidar_rays)
from cqp_env.sources.synthetic.world import _cast, _scene

RAW_CALIB = Path(__file__).resolve().parents[1] / ".." / "shared" / "data" / "kitti_raw_calib" / "2011_09_26"
LOW_RES = 0.7  # lidar horizontal resolution (deg) used to keep tests fast


@pytest.fixture(scope="module")
def urban():
    return SyntheticDrive("urban-traffic", seed=7, horizontal_resolution_deg=LOW_RES)


@pytest.fixture(scope="module")
def urban_frames(urban):
    return [urban.frame(i) for i in (20, 21)]


# -- profiles ----------------------------------------------------------------------------------------
def test_shipped_profiles_load():
    names = available_profiles()
    assert {"urban-traffic", "pedestrian-zone", "residential", "rural", "training"} <= set(names)
    for name in names:
        profile = load_profile(name)
        assert profile.name == name and profile.description


def test_profile_errors_name_file_and_key(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("traffic:\n  parked_per_100m: 3\n  flying_cars: 2\n")
    with pytest.raises(ProfileError, match=r"bad\.yaml: traffic\.flying_cars: unknown key"):
        load_profile(bad)
    bad.write_text("lighting:\n  exposure: [2, 1]\n")
    with pytest.raises(ProfileError, match=r"lighting\.exposure.*\[2, 1\]"):
        load_profile(bad)
    bad.write_text("street:\n  parking: 1.5\n")
    with pytest.raises(ProfileError, match=r"street\.parking: is a probability.*1\.5"):
        load_profile(bad)
    bad.write_text("weather: rain\n")
    with pytest.raises(ProfileError, match="unknown key 'weather'"):
        load_profile(bad)
    with pytest.raises(ProfileError, match="available: .*urban-traffic"):
        load_profile("no-such-profile")


def test_user_profile_extends_a_shipped_one(tmp_path):
    mine = tmp_path / "night-shift.yaml"
    mine.write_text("extends: residential\nname: night-shift\nlighting:\n  exposure: 0.5\n")
    profile = load_profile(mine)
    base = load_profile("residential")
    assert profile.name == "night-shift"
    assert profile.lighting.exposure.lo == profile.lighting.exposure.hi == 0.5
    assert profile.vegetation == base.vegetation and profile.lighting.overcast == base.lighting.overcast


# -- the rig -----------------------------------------------------------------------------------------
def _read_calib(path):
    values = {}
    for line in path.read_text().splitlines():
        key, _, rest = line.partition(":")
        try:
            values[key] = np.array([float(x) for x in rest.split()])
        except ValueError:
            continue
    return values


def test_calibration_is_kittis_2011_09_26_rig():
    if not RAW_CALIB.is_dir():
        pytest.skip(f"real KITTI calibration not found at {RAW_CALIB}")
    cam = _read_calib(RAW_CALIB / "calib_cam_to_cam.txt")
    velo = _read_calib(RAW_CALIB / "calib_velo_to_cam.txt")
    calib = SyntheticDrive("rural", horizontal_resolution_deg=LOW_RES).calibration
    np.testing.assert_allclose(calib.P2, cam["P_rect_02"].reshape(3, 4), rtol=1e-6)
    np.testing.assert_allclose(calib.R0_rect, cam["R_rect_00"].reshape(3, 3), rtol=1e-6)
    np.testing.assert_allclose(calib.Tr_velo_to_cam, np.column_stack([velo["R"].reshape(3, 3), velo["T"]]), rtol=1e-6)


def test_camera_rays_reproject_onto_their_pixels():
    calib = SyntheticDrive("rural", horizontal_resolution_deg=LOW_RES).calibration
    origin, directions = camera_rays()
    rng = np.random.default_rng(0)
    pick = rng.choice(len(directions), 500, replace=False)
    points = origin + directions[pick].astype(np.float64) * rng.uniform(2, 80, (500, 1))
    uv, depth = calib.velo_to_image(points)
    expected = np.column_stack([pick % IMAGE_WIDTH, pick // IMAGE_WIDTH])
    np.testing.assert_allclose(uv, expected, atol=2e-3)
    assert np.all(depth > 0)
    # camera 2 sits ~1.65 m above the road when the Velodyne is 1.73 m up
    assert abs(VELODYNE_HEIGHT + origin[2] - 1.65) < 0.03


def test_barycentric_uv_interpolation_matches_hit_position():
    b = MeshBuilder()
    b.add(quad(-50, -20, 50, 20, 0.0, u_origin=-100.0), "road", (0.3, 0.3, 0.3))
    scene = _scene(b.build(), 0.0)
    rng = np.random.default_rng(1)
    directions = rng.normal(size=(200, 3)).astype(np.float32)
    directions[:, 2] = -np.abs(directions[:, 2]) - 0.2
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    origin = np.array([0.0, 0.0, 1.73], np.float32)
    hits = _cast(scene, origin, directions)
    ok = np.isfinite(hits.t)
    position = origin + directions[ok] * hits.t[ok, None]
    np.testing.assert_allclose(position[:, 2], 0.0, atol=1e-4)
    np.testing.assert_allclose(hits.uv[ok], position[:, :2] + (100.0, 0.0), atol=2e-3)


def test_scan_has_kittis_ring_structure_and_density():
    directions, ring = lidar_rays(0.17)
    assert lidar_columns(0.17) == 2118 and len(directions) == 64 * 2118
    drive = SyntheticDrive("urban-traffic", seed=1)  # full resolution: one cast
    points = drive.frame(0).points
    assert 100_000 <= len(points) <= 135_000, len(points)
    elevation = np.degrees(np.arctan2(points[:, 2], np.hypot(points[:, 0], points[:, 1])))
    rings = np.abs(elevation[:, None] - beam_elevations_deg()[None, :]).argmin(axis=1)
    residual = np.abs(elevation - beam_elevations_deg()[rings])
    assert residual.max() < 0.01
    assert len(np.unique(rings)) == 64
    assert np.all(np.isfinite(points)) and points[:, 3].min() >= 0 and points[:, 3].max() <= 1
    assert np.linalg.norm(points[:, :3], axis=1).max() <= 120.5


def test_road_points_lie_173_below_the_scanner(urban_frames):
    for frame in urban_frames:
        p, lab = frame.points, frame.point_labels
        near = (lab == GROUND) & (np.abs(p[:, 1]) < 2.5) & (p[:, 0] > 3) & (p[:, 0] < 20)
        assert near.sum() > 200
        assert abs(np.median(p[near, 2]) + 1.73) < 0.02
        assert np.percentile(np.abs(p[near, 2] + 1.73), 95) < 0.08


def test_laser_and_camera_agree(urban_frames):
    """Scan points projected into the image land on a pixel of their own class, away from class edges."""
    shares = []
    for frame in urban_frames:
        uv, depth = frame.calib.velo_to_image(frame.points[:, :3].astype(np.float64))
        u, v = np.round(uv[:, 0]).astype(int), np.round(uv[:, 1]).astype(int)
        inside = (depth > 1) & (u >= 3) & (u < IMAGE_WIDTH - 3) & (v >= 3) & (v < IMAGE_HEIGHT - 3)
        u, v, lab = u[inside], v[inside], frame.point_labels[inside]
        labels = frame.labels
        window = np.stack([labels[v + dv, u + du] for dv in range(-3, 4) for du in range(-3, 4)])
        interior = np.all(window == window[0], axis=0)
        assert interior.sum() > 2000
        shares.append(np.mean(labels[v[interior], u[interior]] == lab[interior]))
    assert min(shares) >= 0.97, shares


# -- determinism and motion --------------------------------------------------------------------------
def test_frames_are_deterministic_and_random_access(urban, urban_frames):
    fresh = SyntheticDrive("urban-traffic", seed=7, horizontal_resolution_deg=LOW_RES)
    again = fresh.frame(21)  # built without the cache of frame 20
    first = urban_frames[1]
    assert again.image.tobytes() == first.image.tobytes()
    assert again.points.tobytes() == first.points.tobytes()
    assert again.labels.tobytes() == first.labels.tobytes()
    assert again.point_labels.tobytes() == first.point_labels.tobytes()
    assert again.meta == first.meta and again.timestamp == pytest.approx(2.1)
    other_seed = SyntheticDrive("urban-traffic", seed=8, horizontal_resolution_deg=LOW_RES).frame(21)
    assert other_seed.image.tobytes() != first.image.tobytes()


def test_drive_pickles_as_its_arguments_and_threads_do_not_change_frames(urban, urban_frames):
    import pickle

    copy = pickle.loads(pickle.dumps(SyntheticDrive("urban-traffic", seed=7, horizontal_resolution_deg=LOW_RES,
                                                    threads=1)))
    assert (copy.profile, copy.seed, copy.horizontal_resolution_deg, copy.threads) == (urban.profile, 7, LOW_RES, 1)
    assert len(pickle.dumps(urban)) < 20_000  # the warm street cache is not shipped
    frame = copy.frame(20)  # one ray-casting thread, as in each worker of a parallel writer
    for name in ("image", "points", "labels", "point_labels"):
        assert getattr(frame, name).tobytes() == getattr(urban_frames[0], name).tobytes(), name


def test_consecutive_frames_overlap(urban_frames):
    a, b = urban_frames
    pose_a, pose_b = np.array(a.meta["pose"]), np.array(b.meta["pose"])
    step = np.linalg.norm(pose_b[:3, 3] - pose_a[:3, 3])
    assert 0.7 < step < 1.2  # ~9-10 m/s at 10 Hz
    world = []
    for frame, pose in ((a, pose_a), (b, pose_b)):
        keep = frame.point_labels == BUILDING
        world.append(frame.points[keep, :3] @ pose[:3, :3].T + pose[:3, 3])
    distance, _ = cKDTree(world[0]).query(world[1])
    assert np.mean(distance < 0.3) > 0.8


def test_road_users_move_between_frames(urban):
    t0, t1 = 2.0, 2.1
    before = {a.look: a for a in urban.road_users.at(t0)}
    after = {a.look: a for a in urban.road_users.at(t1)}
    common = [k for k in before if k in after]
    moving = [k for k in common if before[k].speed != 0]
    assert len(moving) >= 5
    for k in moving:
        step = after[k].pose[:3, 3] - before[k].pose[:3, 3]
        assert step[0] == pytest.approx(before[k].speed * 0.1, abs=1e-9)
    assert any(before[k].kind == "vehicle" for k in moving)


# -- profiles differ ---------------------------------------------------------------------------------
def _stats(name, seed=3, indices=(0, 60)):
    drive = SyntheticDrive(name, seed=seed, horizontal_resolution_deg=2.0)
    frames = [drive.frame(i) for i in indices]
    labels = np.concatenate([f.labels.ravel() for f in frames])
    share = np.bincount(labels, minlength=7) / labels.size
    image = np.concatenate([f.image.reshape(-1, 3) for f in frames]).astype(float)
    return share, image.mean(axis=0)


def test_profiles_differ_as_documented():
    urban, urban_rgb = _stats("urban-traffic")
    zone, zone_rgb = _stats("pedestrian-zone")
    rural, rural_rgb = _stats("rural")
    assert zone[PEDESTRIAN] > 3 * urban[PEDESTRIAN] and zone[PEDESTRIAN] > 0.01
    assert urban[VEHICLE] > 2 * zone[VEHICLE] and urban[VEHICLE] > 0.02
    assert rural[VEGETATION] > 3 * urban[VEGETATION]
    assert rural[SKY] > urban[SKY] and rural[BUILDING] < 0.05 < urban[BUILDING]
    # the pedestrian zone's low warm sun: redder than blue, unlike the others
    assert zone_rgb[0] / zone_rgb[2] > 1.05 * urban_rgb[0] / urban_rgb[2]


# -- bad input ---------------------------------------------------------------------------------------
def test_bad_arguments_are_named():
    with pytest.raises(ValueError, match="seed"):
        SyntheticDrive("rural", seed=-1)
    with pytest.raises(ValueError, match="horizontal_resolution_deg"):
        SyntheticDrive("rural", horizontal_resolution_deg=0.0)
    with pytest.raises(ValueError, match="frame index"):
        SyntheticDrive("rural", horizontal_resolution_deg=LOW_RES).frame(-3)
    with pytest.raises(ValueError, match="threads must be a non-negative integer.*-1"):
        SyntheticDrive("rural", threads=-1)


def test_motion_blur_smears_along_the_ego_motion(tmp_path):
    """On a straight road, motion blur smears the image most near the image borders (fast apparent motion) and
    least near the focus of expansion straight ahead; labels and scan are untouched. The smear of a region is its
    change per unit of the sharp image's gradient (about the blur length in pixels), so that a region's own
    contrast (a clipped sky edge, a plain road) does not decide the comparison."""
    straight = "extends: urban-traffic\nstreet:\n  bend: 0\ndrive:\n  heading_wobble_deg: 0\n  lateral_wobble: 0\n"
    blurred = tmp_path / "blurred.yaml"
    blurred.write_text(straight + "camera:\n  motion_blur: true\n  exposure_time: 0.03\n  noise: 0\n")
    sharp = tmp_path / "sharp.yaml"
    sharp.write_text(straight + "camera:\n  noise: 0\n")
    a = SyntheticDrive(sharp, seed=2, horizontal_resolution_deg=2.0).frame(5)
    b = SyntheticDrive(blurred, seed=2, horizontal_resolution_deg=2.0).frame(5)
    assert np.array_equal(a.labels, b.labels) and np.array_equal(a.points, b.points)
    diff = np.abs(a.image.astype(int) - b.image.astype(int)).mean(axis=2)
    grey = cv2.cvtColor(a.image, cv2.COLOR_RGB2GRAY).astype(float)
    gradient = np.hypot(cv2.Sobel(grey, -1, 1, 0), cv2.Sobel(grey, -1, 0, 1)) / 8  # grey levels per pixel

    def smear(region):
        return diff[region].sum() / gradient[region].sum()

    centre = smear(np.s_[150:200, 580:640])
    for border in (np.s_[250:, :150], np.s_[250:, -150:]):
        assert smear(border) > 3 * centre and diff[border].mean() > 0.5


def test_route_bends_within_the_profiles_curvature():
    from cqp_env.sources.synthetic.route import route

    profile = load_profile("rural")
    r = route(profile, seed=5)
    s = np.arange(0.0, 5000.0, 0.5)
    y = r.offset(s)
    curvature = np.abs(np.gradient(np.gradient(y, s), s)) / (1 + np.gradient(y, s) ** 2) ** 1.5
    assert curvature.max() <= profile.street.bend.hi * 1.01
    assert np.ptp(r.heading(s)) > np.radians(5)  # it does bend
    np.testing.assert_allclose(np.tan(r.heading(s[1:-1])), np.gradient(y, s)[1:-1], atol=1e-5)
    # bending keeps distances across the road: the two kerbs stay a road width apart
    left = r.bend(np.column_stack([s, np.full_like(s, 4.0), np.zeros_like(s)]))
    right = r.bend(np.column_stack([s, np.full_like(s, -4.0), np.zeros_like(s)]))
    np.testing.assert_allclose(np.linalg.norm(left - right, axis=1), 8.0, rtol=1e-9)


@pytest.mark.parametrize("name", ["urban-traffic", "pedestrian-zone", "residential", "rural", "training"])
def test_the_ground_is_watertight(name):
    """No camera ray below the horizon escapes to the sky (kerb ends, side streets, chunk seams, far fields)."""
    labels = SyntheticDrive(name, seed=11, horizontal_resolution_deg=5.0).frame(250).labels
    assert not np.any(labels[230:] == SKY), f"{name}: sky below the horizon"


def test_downward_faces_are_lit_by_the_ground_not_the_sky():
    """The lower hemisphere of a surface sees the sunlit street: an awning's underside under a blue sky gets
    light warmer than the sky's (a yellow fabric stays yellow, not foliage-olive); all three surfaces in shade, the
    street lit by a strong sun outshines a clear sky, so the underside (street only) gets more than a wall (half
    street, half sky), and the wall more than the road (sky only)."""
    from cqp_env.sources.synthetic.shading import lighting, radiance

    light = lighting(load_profile("urban-traffic"), 1)
    assert light.ambient_rgb[2] > light.ambient_rgb[0]  # a bluish sky on this drive
    normals = np.array([[0, 0, -1], [0, -1, 0], [0, 0, 1]], np.float32)  # underside, wall, road
    grey, yellow = np.full((3, 3), 0.5, np.float32), np.tile(np.float32([0.68, 0.56, 0.04]), (3, 1))
    args = (normals, np.tile(np.float32([0, 1, 0]), (3, 1)), np.zeros(3, np.float32), np.ones(3, np.float32),
            np.zeros(3, np.float32), light)
    under, wall, road = radiance(grey, *args)
    assert under[0] / under[2] > 1.02 * light.ambient_rgb[0] / light.ambient_rgb[2]
    assert 0 < road.sum() < wall.sum() < under.sum()
    tinted = radiance(yellow, *args)[0]
    assert tinted[0] > tinted[1]  # red above green: the hue of yellow, not of leaves
