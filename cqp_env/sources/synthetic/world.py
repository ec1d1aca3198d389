"""`SyntheticDrive`: the simulated KITTI drive — street, road users, camera image, laser scan and labels.

Frame i depends only on (profile, seed, i): the static street near the ego vehicle is built from the
chunks around it (and cached while the ego vehicle stays in one chunk), the road users from their
conveyors at time i / 10 Hz, and all noise from generators keyed by (seed, i).
"""
from __future__ import annotations

from collections import OrderedDict
from dataclasses import dataclass
from time import perf_counter

import numpy as np
import open3d as o3d

from ..frame import Frame
from .actors import CAR_COLOURS, CLOTH_COLOURS, SKIN_COLOURS, cyclist_mesh, pedestrian_mesh, vehicle_mesh
from .hit_attributes import hit_attributes
from .layout import CHUNK_LENGTH, ChunkBuilder, far_ground
from .materials import MATERIAL_CLASS, MATERIAL_PENETRATION, NO_HIT
from .meshes import Mesh, dot3, rotate, rotate_each
from .motion import FRAME_RATE, RoadUsers, ego_motion
from .profile import load_profile
from .route import route
from .sensors import (IMAGE_HEIGHT, IMAGE_WIDTH, camera_rays, kitti_calibration, laser_model, lidar_rays,
                      sweep_times)
from .shading import camera_model, develop, haze, lighting, motion_blur, radiance, sky
from .ray_array import ray_array
from .rng import generator
from .scan_points import incidence, scan_points
from .surface_rays import surface_rays
from .textures import surface

CHUNKS_BEHIND, CHUNKS_AHEAD = 4, 10
# bump when the world's code renders other frames from the same profile and seed (a source's identity carries it,
# so caches of frames from an older world are not reused; 2: KITTI's light and tone curve, docs/results 2026-12-24)
WORLD_VERSION = 2
SHADOW_BIAS = 0.03      # metres: shadow rays start this far off the surface
AMBIENT_REACH = 4.0     # metres: cover closer than this above a surface blocks most sky light
AMBIENT_UNDER = 0.3


@dataclass
class _Scene:
    """A RaycastingScene over one mesh (coordinates relative to origin_x) and, per triangle, the attributes
    the shaders need (see `_attributes`), plus a last row of zeros that rays which hit nothing pick up;
    `threads` is open3d's thread count for casting (0 = automatic)."""

    scene: o3d.t.geometry.RaycastingScene
    attributes: np.ndarray
    origin_x: float
    threads: int = 0


def _attributes(mesh: Mesh) -> np.ndarray:
    """Per triangle: colour (3), texture parameters (2), material (1) and the uvs of its corners (6)."""
    return np.concatenate([mesh.colour, mesh.param, mesh.material[:, None].astype(np.float32),
                           np.take(mesh.uvs, mesh.triangles, axis=0).reshape(-1, 6)], axis=1).astype(np.float32)


def _scene(mesh: Mesh, origin_x: float, attributes=None, threads: int = 0) -> _Scene:
    """Build the ray-casting scene of a mesh (its attributes may be given when already computed)."""
    scene = o3d.t.geometry.RaycastingScene(nthreads=threads)
    if len(mesh.triangles):
        scene.add_triangles(o3d.core.Tensor.from_numpy(mesh.vertices), o3d.core.Tensor.from_numpy(mesh.triangles))
    attributes = _attributes(mesh) if attributes is None else attributes
    return _Scene(scene, np.vstack([attributes, np.zeros((1, 12), np.float32)]), origin_x, threads)


@dataclass
class _Hits:
    """Closest hits of N rays (t = inf and material NO_HIT where a ray hits nothing)."""

    t: np.ndarray
    normal: np.ndarray
    material: np.ndarray
    uv: np.ndarray
    colour: np.ndarray
    param: np.ndarray


def _cast(scene: _Scene, origins, directions) -> _Hits:
    """Closest hits of rays (origins N×3 or 3, directions N×3, float32); normals face the ray."""
    result = scene.scene.cast_rays(o3d.core.Tensor.from_numpy(ray_array(origins, directions)), nthreads=scene.threads)
    t = result["t_hit"].numpy()
    normal, material, uv, colour, param = hit_attributes(
        t, result["primitive_ids"].numpy(), result["primitive_normals"].numpy(), result["primitive_uvs"].numpy(),
        np.ascontiguousarray(directions), scene.attributes, NO_HIT)
    return _Hits(t, normal, material, uv, colour, param)


class SyntheticDrive:
    """A simulated KITTI drive along a procedural street, recorded at 10 Hz.

    `frame(i)` is the camera-2 image, the Velodyne scan and their ground-truth classes at time i / 10 s;
    it depends only on (profile, seed, i). `threads` is open3d's thread count for ray casting (0 = automatic);
    frames do not depend on it. `timings` accumulates the seconds spent in ray casting, in shading and in
    building geometry, for benchmarks. A drive pickles as its arguments, without its caches.

    >>> drive = SyntheticDrive("residential", seed=3, horizontal_resolution_deg=0.7)
    >>> frame = drive.frame(0)
    >>> frame.image.shape, frame.points.shape[1], frame.labels.dtype
    ((375, 1242, 3), 4, dtype('uint8'))
    """

    def __init__(self, profile="urban-traffic", seed: int = 0, horizontal_resolution_deg: float = 0.17,
                 threads: int = 0):
        if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
            raise ValueError(f"seed must be a non-negative integer, got {seed!r}")
        if isinstance(threads, bool) or not isinstance(threads, (int, np.integer)) or threads < 0:
            raise ValueError(f"threads must be a non-negative integer (0 = automatic), got {threads!r}")
        self.threads = int(threads)
        self.profile = load_profile(profile)
        self.seed = int(seed)
        self.horizontal_resolution_deg = float(horizontal_resolution_deg)
        lidar_rays(self.horizontal_resolution_deg)  # validates the resolution
        self.calibration = kitti_calibration()
        self.drive = f"{self.profile.name}_{self.seed:04d}"
        self._chunks = ChunkBuilder(self.profile, self.seed)
        self.section = self._chunks.section
        self.ego = ego_motion(self.profile, self.seed, self.section)
        self.route = route(self.profile, self.seed)
        self.road_users = RoadUsers(self.profile, self.seed, self.section, self.ego)
        self.light = lighting(self.profile, self.seed)
        self.camera = camera_model(self.profile, self.seed)
        self.laser = laser_model(self.profile, self.seed)
        self._static = OrderedDict()
        self._vehicle_meshes = {}
        self.timings = {"geometry": 0.0, "raycast": 0.0, "shading": 0.0}

    def __repr__(self):
        return (f"SyntheticDrive(profile={self.profile.name!r}, seed={self.seed}, "
                f"horizontal_resolution_deg={self.horizontal_resolution_deg})")

    def __reduce__(self):
        return SyntheticDrive, (self.profile, self.seed, self.horizontal_resolution_deg, self.threads)

    def frames(self, n: int, start: int = 0):
        """Yield frames start, start+1, …, start+n−1."""
        for index in range(start, start + n):
            yield self.frame(index)

    def frame(self, index: int) -> Frame:
        """Frame `index`: camera image, scan and their labels at time index / 10 Hz."""
        if isinstance(index, bool) or not isinstance(index, (int, np.integer)) or index < 0:
            raise ValueError(f"frame index must be a non-negative integer, got {index!r}")
        clock = perf_counter()
        t = index / FRAME_RATE
        layout_pose = self.ego.pose(t)
        pose = self.route.bend_pose(layout_pose)
        static_mesh, static_attributes, origin_x = self._street(layout_pose[0, 3])
        moving = self._moving_mesh(t, origin_x)
        scene = _scene(Mesh.concat([static_mesh, moving]), origin_x,
                       np.vstack([static_attributes, _attributes(moving)]), self.threads)
        rotation = pose[:3, :3].astype(np.float32)
        origin = (pose[:3, 3] - (origin_x, 0.0, 0.0)).astype(np.float32)
        cam_origin, cam_dirs = camera_rays()
        cam_o = rotation @ cam_origin + origin
        cam_d = rotate(cam_dirs, rotation)
        lidar_dirs, ring = lidar_rays(self.horizontal_resolution_deg)
        lidar_origins, world_dirs = self._lidar_rays(t, lidar_dirs, rotation, origin, origin_x)
        clock = self._tick("geometry", clock)

        hits = _cast(scene, cam_o, cam_d)
        lidar_hits = _cast(scene, lidar_origins, world_dirs)
        clock = self._tick("raycast", clock)
        image, labels = self._render(scene, hits, cam_o, cam_d, pose, index)
        points, point_labels = self._scan(lidar_hits, lidar_dirs, ring, world_dirs, index)
        self._tick("shading", clock)
        return Frame(image=image, points=points, calib=self.calibration, drive=self.drive, index=int(index),
                     timestamp=t, labels=labels, point_labels=point_labels,
                     meta={"pose": pose.tolist(), "profile": self.profile.name, "seed": self.seed})

    def _lidar_rays(self, t, lidar_dirs, rotation, origin, origin_x):
        """World origins and directions of the scan's rays: from the frame's pose, or with sweep motion,
        each column from the pose of its own firing time."""
        if not self.profile.lidar.sweep_motion:
            return origin, rotate(lidar_dirs, rotation)
        times = sweep_times(self.horizontal_resolution_deg)
        poses = self.route.bend_poses(self.ego.poses(t + times), origin_x).astype(np.float32)
        columns = len(times)
        world = rotate_each(lidar_dirs, np.ascontiguousarray(poses[:, :3, :3]), np.arange(len(lidar_dirs)) % columns)
        origins = np.broadcast_to(poses[None, :, :3, 3], (len(lidar_dirs) // columns, columns, 3)).reshape(-1, 3)
        return origins, world

    def _tick(self, key, since):
        now = perf_counter()
        self.timings[key] += now - since
        return now

    # -- geometry -----------------------------------------------------------------------------------
    def _street(self, x_ego: float):
        """(mesh, attributes, origin_x) of the street around chunk ⌊x_ego / CHUNK_LENGTH⌋, relative to
        origin_x (the chunk's start); cached for the two most recent chunks."""
        k = int(np.floor(x_ego / CHUNK_LENGTH))
        if k in self._static:
            self._static.move_to_end(k)
            return self._static[k]
        origin_x = k * CHUNK_LENGTH
        parts = [self._chunks.chunk(j).transformed(_shift((j - k) * CHUNK_LENGTH))
                 for j in range(k - CHUNKS_BEHIND, k + CHUNKS_AHEAD + 1)]
        first, last = (k - CHUNKS_BEHIND) * CHUNK_LENGTH, (k + CHUNKS_AHEAD + 1) * CHUNK_LENGTH
        parts.append(far_ground(self.section, last, last + 4000.0, origin_x))
        parts.append(far_ground(self.section, first - 4000.0, first, origin_x))
        parts.append(far_ground(self.section, first, last, origin_x, with_road=False))
        mesh = Mesh.concat(parts)
        mesh.vertices = self.route.bend(mesh.vertices, origin_x).astype(np.float32)
        self._static[k] = (mesh, _attributes(mesh), origin_x)
        while len(self._static) > 2:
            self._static.popitem(last=False)
        return self._static[k]

    def _moving_mesh(self, t: float, origin_x: float) -> Mesh:
        """The road users at time t, relative to origin_x: their meshes moved by one vectorised transform."""
        actors = self.road_users.at(t)
        if not actors:
            return Mesh.concat([])
        meshes = []
        for actor in actors:
            if actor.kind == "vehicle":
                key = actor.look[:2]
                if key not in self._vehicle_meshes:
                    self._vehicle_meshes[key] = vehicle_mesh(key[0], CAR_COLOURS[key[1]])
                meshes.append(self._vehicle_meshes[key])
            else:
                height, skin, top, bottom, _ = actor.look
                colours = (SKIN_COLOURS[skin], CLOTH_COLOURS[top], CLOTH_COLOURS[bottom])
                meshes.append(pedestrian_mesh(height, actor.phase, actor.speed != 0, colours)
                              if actor.kind == "pedestrian"
                              else cyclist_mesh(height, actor.phase, colours, CLOTH_COLOURS[top]))
        poses = self.route.bend_poses(np.stack([a.pose for a in actors]), origin_x)
        mesh = Mesh.concat(meshes)
        owner = np.repeat(np.arange(len(actors)), [len(m.vertices) for m in meshes])
        mesh.vertices = (rotate_each(mesh.vertices, poses[:, :3, :3].astype(np.float32), owner)
                         + poses[:, :3, 3].astype(np.float32)[owner])
        return mesh

    # -- camera -------------------------------------------------------------------------------------
    def _render(self, scene, hits: _Hits, origin, directions, pose, index):
        """The camera image and its label image; surfaces are shaded for every pixel, then the pixels
        whose ray hit nothing get the sky."""
        labels = np.take(MATERIAL_CLASS, hits.material).reshape(IMAGE_HEIGHT, IMAGE_WIDTH)
        miss = np.flatnonzero(~np.isfinite(hits.t))
        distance = hits.t.copy()
        distance[miss] = 0.0
        surf = surface(hits.material, hits.uv, hits.colour, hits.param, wetness=self.light.wetness)
        sun, sky_light = self._visibility(scene, (origin, directions, distance), hits.normal)
        linear = haze(radiance(surf.albedo, hits.normal, directions, sun, sky_light, surf.gloss, self.light),
                      distance, self.light)
        linear[miss] = sky(np.take(directions, miss, axis=0), self.light, pose[:2, 3])
        linear = linear.reshape(IMAGE_HEIGHT, IMAGE_WIDTH, 3)
        if self.camera.motion_blur:
            linear = motion_blur(linear, hits.t.reshape(IMAGE_HEIGHT, IMAGE_WIDTH), pose,
                                 self.route.bend_pose(self.ego.pose(index / FRAME_RATE - self.camera.exposure_time)),
                                 self.calibration)
        image = develop(linear, self.light, self.camera, generator(self.seed, "noise", index))
        return image, labels

    def _visibility(self, scene, hit_rays, normal):
        """(sun, sky) visibility of the hits of camera rays (`hit_rays`: origin, directions, distance): sun 1 where a shadow ray towards the sun is not blocked;
        sky 1 except on upward-facing surfaces with something within AMBIENT_REACH metres above them
        (under cars, trees, awnings), where only AMBIENT_UNDER of the sky light arrives."""
        sun = np.zeros(len(normal), np.float32)
        sky_light = np.ones(len(normal), np.float32)
        facing = np.flatnonzero(dot3(normal, self.light.sun_direction) > 0)
        if self.light.overcast < 1 and len(facing):
            sun[facing] = ~self._occluded(scene, hit_rays, normal, facing, self.light.sun_direction)
        # sky cover varies slowly: test it on every second pixel of every second row, spread to 2×2 blocks
        upward = (normal[:, 2] > 0.7).reshape(IMAGE_HEIGHT, IMAGE_WIDTH)
        sampled = np.zeros_like(upward)
        sampled[::2, ::2] = upward[::2, ::2]
        up = np.flatnonzero(sampled)
        if len(up):
            covered = np.zeros_like(upward)
            covered.ravel()[up] = self._occluded(scene, hit_rays, normal, up, np.array([0, 0, 1], np.float32),
                                                 AMBIENT_REACH)
            blocks = np.repeat(np.repeat(covered[::2, ::2], 2, axis=0), 2, axis=1)[:IMAGE_HEIGHT, :IMAGE_WIDTH]
            sky_light[(blocks & upward).ravel()] = AMBIENT_UNDER
        return sun, sky_light

    def _occluded(self, scene, hit_rays, normal, index, direction, reach=np.inf):
        """Whether rays from just above the surfaces of hits `index` (of `hit_rays`) towards `direction` hit something
        within `reach`."""
        rays = surface_rays(*hit_rays, normal, index, direction, np.float32(SHADOW_BIAS))
        clock = perf_counter()
        blocked = scene.scene.test_occlusions(o3d.core.Tensor.from_numpy(rays), tfar=reach,
                                              nthreads=scene.threads).numpy()
        self.timings["raycast"] += perf_counter() - clock
        self.timings["shading"] -= perf_counter() - clock
        return blocked

    # -- laser --------------------------------------------------------------------------------------
    def _scan(self, hits: _Hits, velo_dirs, ring, world_dirs, index):
        """Laser returns (N×4: x, y, z, reflectance in the Velodyne frame) and their classes, ring-major."""
        rng = generator(self.seed, "noise", index, 1)
        laser = self.laser
        sel = np.flatnonzero(laser.in_range(hits.t, ring))
        surf = surface(hits.material[sel], np.take(hits.uv, sel, axis=0), np.take(hits.colour, sel, axis=0),
                       np.take(hits.param, sel, axis=0), with_albedo=False,
                       wetness=self.light.wetness)
        cos_inc = incidence(hits.normal, world_dirs, sel)
        distance = hits.t[sel]
        u = rng.random((3, len(sel)), dtype=np.float32)
        returned = laser.returns(surf.reflectance, surf.glass, cos_inc, distance, u)
        sel, distance, reflectance, cos_inc = sel[returned], distance[returned], surf.reflectance[returned], cos_inc[returned]
        measured = distance + rng.standard_normal(len(sel), dtype=np.float32) * np.float32(laser.range_noise)
        depth = np.take(MATERIAL_PENETRATION, hits.material[sel])
        porous = np.flatnonzero(depth > 0)
        measured[porous] += np.minimum(rng.exponential(depth[porous]), 3 * depth[porous]).astype(np.float32)
        intensity = (reflectance * (0.8 + 0.2 * cos_inc) * laser.beam_gain[ring[sel]]
                     + 0.03 * rng.standard_normal(len(sel), dtype=np.float32))
        points = scan_points(velo_dirs, sel, measured, intensity, intensity.dtype.type(100))
        return points, np.take(MATERIAL_CLASS, hits.material[sel])


def _shift(dx: float):
    m = np.eye(4)
    m[0, 3] = dx
    return m
