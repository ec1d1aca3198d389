"""The simulated world's compiled loops against the numpy forms they replaced, kept here as the reference: the same
bits on random inputs (with the near-zero and signed-zero cases where an order of operations would show) and on
the rays of a rendered frame."""
from __future__ import annotations

import numpy as np
import open3d as o3d
import pytest

from cqp_env.sources.synthetic import SyntheticDrive
from cqp_env.sources.synthetic.hit_attributes import hit_attributes
from cqp_env.sources.synthetic.irradiance import diffuse_light, hazed
from cqp_env.sources.synthetic import textures
from cqp_env.sources.synthetic.materials import (MATERIAL_GLASS, MATERIAL_GLOSS, MATERIAL_ID, MATERIAL_REFLECTANCE,
                                                 NO_HIT)
from cqp_env.sources.synthetic.meshes import Mesh, dot3, rotate, rotate_each
from cqp_env.sources.synthetic.ray_array import ray_array
from cqp_env.sources.synthetic.reflection import sky_reflection
from cqp_env.sources.synthetic.scan_points import incidence, scan_points
from cqp_env.sources.synthetic.sensor_response import sensor_response
from cqp_env.sources.synthetic.sensors import camera_rays
from cqp_env.sources.synthetic.surface_rays import surface_rays
from cqp_env.sources.synthetic.textures import (STREET_MATERIALS, TILE, _noise_tile, facade_windows, lane_marking,
                                                noise, surface, wet_street)
from cqp_env.sources.synthetic.world import _attributes, _scene


def same_bits(a, b):
    """Equal dtype, shape and bytes (so -0.0 ≠ 0.0 and NaN = NaN)."""
    a, b = np.ascontiguousarray(a), np.ascontiguousarray(b)
    return a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()


@pytest.fixture(scope="module")
def camera_cast():
    """Frame 20 of urban-traffic seed 7: its scene, camera directions and open3d's raw closest hits."""
    drive = SyntheticDrive("urban-traffic", seed=7, horizontal_resolution_deg=2.0, threads=1)
    layout_pose = drive.ego.pose(2.0)
    pose = drive.route.bend_pose(layout_pose)
    static, attributes, origin_x = drive._street(layout_pose[0, 3])
    moving = drive._moving_mesh(2.0, origin_x)
    scene = _scene(Mesh.concat([static, moving]), origin_x, np.vstack([attributes, _attributes(moving)]), 1)
    rotation = pose[:3, :3].astype(np.float32)
    origin, directions = camera_rays()
    rays = np.empty((len(directions), 6), np.float32)
    rays[:, :3] = rotation @ origin + (pose[:3, 3] - (origin_x, 0, 0)).astype(np.float32)
    rays[:, 3:] = rotate_reference(directions, rotation)
    result = scene.scene.cast_rays(o3d.core.Tensor.from_numpy(rays), nthreads=1)
    return scene, rays[:, 3:].copy(), {key: result[key].numpy() for key in
                                      ("t_hit", "primitive_ids", "primitive_normals", "primitive_uvs")}


# -- numpy references: the code the kernels replaced --------------------------------------------------------------
def rotate_reference(vectors, matrix):
    m = np.asarray(matrix, dtype=vectors.dtype)
    return vectors[:, 0:1] * m[:, 0] + vectors[:, 1:2] * m[:, 1] + vectors[:, 2:3] * m[:, 2]


def dot3_reference(vectors, direction):
    d = np.asarray(direction, dtype=vectors.dtype)
    return vectors[:, 0] * d[0] + vectors[:, 1] * d[1] + vectors[:, 2] * d[2]


def hit_attributes_reference(t, primitive, normal, bary, directions, attributes):
    miss = ~np.isfinite(t)
    prim = primitive.astype(np.int64)
    prim[miss] = len(attributes) - 1
    rows = np.take(attributes, prim, axis=0)
    material = rows[:, 5].astype(np.uint8)
    material[miss] = NO_HIT
    corners = rows[:, 6:]
    uv = (corners[:, 0:2] + bary[:, :1] * (corners[:, 2:4] - corners[:, 0:2])
          + bary[:, 1:] * (corners[:, 4:6] - corners[:, 0:2]))
    normal = np.where((np.einsum("ij,ij->i", normal, directions) > 0)[:, None], -normal, normal)
    return normal, material, uv, rows[:, :3], rows[:, 3:5]


def noise_reference(u, v, cell):
    tile = _noise_tile()
    x, y = u / cell, v / cell
    fx, fy = np.floor(x), np.floor(y)
    ax, ay = (x - fx).astype(np.float32), (y - fy).astype(np.float32)
    i0, j0 = fx.astype(np.int64) & (TILE - 1), fy.astype(np.int64) & (TILE - 1)
    i1, j1 = (i0 + 1) & (TILE - 1), (j0 + 1) & (TILE - 1)
    top = tile[j0, i0] * (1 - ax) + tile[j0, i1] * ax
    bottom = tile[j1, i0] * (1 - ax) + tile[j1, i1] * ax
    return top * (1 - ay) + bottom * ay


# textures.surface as numpy computed it; without `detail`, its leaf clusters, weathering and repairs as ones
def _hash(i, j):
    h = (i.astype(np.int64) * 73856093) ^ (j.astype(np.int64) * 19349663)
    return ((h * 2654435761) & 0xFFFF).astype(np.float32) / 65536.0


def leaf_clusters(u, v, cell):
    n = noise_reference(u + 41.0, v + 7.0, cell) * 0.6 + noise_reference(u + 3.0, v + 59.0, cell * 0.45) * 0.4
    return 0.2 + 1.4 * np.clip((n - 0.25) * 2.0, 0.0, 1.0)


def weathering(u, v):
    streaks = noise_reference(u / 0.35, v / 4.0, 1.0)              # long vertical streaks
    patches = noise_reference(u + 13.0, v + 29.0, 0.9)
    return 0.6 + 0.4 * streaks + 0.3 * np.clip((patches - 0.3) * 2.0, 0.0, 1.0)


def repairs(u, v):
    patch = noise_reference(u + 71.0, v + 23.0, 1.3)
    stain = noise_reference(u + 5.0, v + 97.0, 0.4)
    return np.where(patch > 0.62, 0.78, 1.0) * (0.92 + 0.2 * stain)


def _ones(u, v, *cell):
    return np.ones_like(u)


def surface_reference(material, uv, colour, param, with_albedo=True, wetness=0.0, detail=True):
    reflectance = MATERIAL_REFLECTANCE[material]
    glass = MATERIAL_GLASS[material]
    gloss = MATERIAL_GLOSS[material]
    albedo = colour.astype(np.float32, copy=True) if with_albedo else None
    u, v = uv[:, 0], uv[:, 1]
    order = np.argsort(material, kind="stable")  # radix sort of uint8: hits grouped by material
    bounds = np.searchsorted(material[order], np.arange(len(MATERIAL_ID) + 1))

    def where(name):
        m = MATERIAL_ID[name]
        return order[bounds[m]:bounds[m + 1]]

    idx = where("road")
    if len(idx):
        road_uv, road_param = uv[idx], param[idx]
        paint = lane_marking(road_uv, road_param)
        reflectance[idx[paint]] = 0.75
        if with_albedo:
            ru, rv = road_uv[:, 0], road_uv[:, 1]
            fine = noise_reference(ru, rv, 0.055)
            coarse = noise_reference(ru + 31.0, rv, 1.76)
            width = np.maximum(road_param[:, 0], 1.0)
            track = 1.0 - 0.08 * np.exp(-((np.mod(rv, width) - 0.25 * width) ** 2) / 0.1)  # worn wheel tracks
            local = colour[idx] * ((0.75 + 0.35 * fine) * (0.85 + 0.3 * coarse) * track * (repairs if detail else _ones)(ru, rv))[:, None]
            local[paint] = (0.75 + 0.1 * fine[paint])[:, None] * np.array([0.95, 0.95, 0.92], np.float32)
            albedo[idx] = local
    for name, tile in (("sidewalk", 0.35), ("plaza", 0.6)):
        idx = where(name)
        if len(idx) and with_albedo:
            cu, cv = np.floor(u[idx] / tile), np.floor(v[idx] / tile)
            fu, fv = u[idx] / tile - cu, v[idx] / tile - cv
            joint = (fu < 0.05) | (fv < 0.05)
            shade = ((0.88 + 0.2 * _hash(cu, cv)) * (0.85 + 0.3 * noise_reference(u[idx], v[idx], 0.11)) * np.where(joint, 0.72, 1.0)
                     * (repairs if detail else _ones)(u[idx], v[idx]))
            albedo[idx] *= shade[:, None]
    for name, cell, contrast, clusters in (("grass", 0.11, 0.9, 0.5), ("foliage", 0.09, 1.2, 0.32),
                                           ("hedge", 0.07, 1.0, 0.25)):
        idx = where(name)
        if len(idx) and with_albedo:
            n1 = noise_reference(u[idx], v[idx], cell)
            n2 = noise_reference(u[idx] + 17.0, v[idx] + 5.0, cell * 12)
            shade = (1 - contrast / 2) + contrast * n1
            albedo[idx] *= (shade * (leaf_clusters if detail else _ones)(u[idx], v[idx], clusters))[:, None] * (0.8 + 0.4 * n2[:, None])
            albedo[idx, 0] *= 0.8 + 0.5 * n2       # yellowish and dark-green patches
    idx = where("facade")
    if len(idx):
        facade_uv, facade_param = uv[idx], param[idx]
        window, frame = facade_windows(facade_uv, facade_param)
        reflectance[idx[window]] = 0.05
        glass[idx[window]] = True
        gloss[idx[window]] = 0.45
        if with_albedo:
            fu, fv = facade_uv[:, 0], facade_uv[:, 1]
            fh = np.maximum(facade_param[:, 0], 1.0)
            cornice = np.mod(fv, fh) < 0.12
            local = colour[idx] * ((0.9 + 0.15 * noise_reference(fu, fv, 0.22)) * np.where(cornice, 0.82, 1.0)
                                   * (weathering if detail else _ones)(fu, fv))[:, None]
            spacing = np.maximum(facade_param[window, 1], 1.0)
            lit = _hash(np.floor((fu[window] + 500.0) / spacing), np.floor(fv[window] / fh[window]))
            local[window] = (0.04 + 0.12 * lit ** 2)[:, None] * np.array([0.9, 1.0, 1.1], np.float32)
            local[frame] = 0.7
            albedo[idx] = local
    for name, cu_, cv_, amount in (("trunk", 0.02, 0.4, 0.5), ("roof", 0.3, 0.05, 0.3), ("kerb", 0.11, 0.11, 0.3),
                                   ("cloth", 0.05, 0.05, 0.2), ("metal", 0.1, 0.1, 0.2), ("clutter", 0.1, 0.1, 0.3)):
        idx = where(name)
        if len(idx) and with_albedo:
            shade = (1 - amount / 2) + amount * noise_reference(u[idx] / cu_ * 0.1, v[idx] / cv_ * 0.1, 0.1)
            albedo[idx] *= shade[:, None]
    idx = where("paint")
    if len(idx):  # light paints return more laser light than dark ones
        reflectance[idx] *= 0.6 + 0.8 * colour[idx].mean(axis=1)
    if wetness > 0:
        wet_street(albedo, reflectance, gloss, np.concatenate([where(name) for name in STREET_MATERIALS]), wetness)
    return albedo, reflectance, glass, gloss


def diffuse_light_reference(albedo, normal, sun, sky_light, sun_direction, sun_rgb, ambient_rgb, bounce):
    cos_sun = np.clip(dot3_reference(normal, sun_direction), 0, None) * sun
    up = normal[:, 2]
    sky_view = (0.5 + 0.5 * up) * sky_light
    colour = np.multiply.outer(cos_sun, sun_rgb)
    colour += np.multiply.outer(sky_view, ambient_rgb)
    colour += np.multiply.outer(0.5 - 0.5 * up, bounce)
    colour *= albedo
    return colour


def hazed_reference(colour, transmission, horizon):
    colour = colour.copy()
    colour -= horizon
    colour *= transmission[:, None]
    colour += horizon
    return colour


def sky_reflection_reference(colour, normal, view, gloss, env_up, env_down):
    colour = colour.copy()
    glossy = gloss > 0
    if np.any(glossy):
        n, d = normal[glossy], view[glossy]
        cos_view = np.clip(-(n * d).sum(axis=1), 0, 1)
        fresnel = 0.04 + 0.96 * (1 - cos_view) ** 5
        reflected = d - 2 * (n * d).sum(axis=1, keepdims=True) * n
        env = np.where(reflected[:, 2:3] > 0, env_up, env_down)
        weight = (gloss[glossy] * (0.1 + 0.9 * fresnel))[:, None]
        colour[glossy] = colour[glossy] * (1 - 0.5 * weight) + weight * env
    return colour


def sensor_response_reference(image, gain, tone, sigma, noise, steps_per_unit):
    image = image * gain
    index = np.clip(image * steps_per_unit, 0, len(tone) - 1).astype(np.int32)
    image = tone[index] + sigma[index] * noise
    return np.clip(image * 255 + 0.5, 0, 255).astype(np.uint8)


def random_vectors(rng, n, dtype=np.float32):
    """Random vectors with zeros, signed zeros and tiny components mixed in."""
    v = rng.normal(size=(n, 3)).astype(dtype)
    v[rng.random((n, 3)) < 0.05] = 0.0
    v[rng.random((n, 3)) < 0.05] = -0.0
    v[rng.random((n, 3)) < 0.05] *= dtype(1e-30)
    return v


# -- the kernels --------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("dtype", [np.float32, np.float64])
def test_rotate_and_dot3_are_the_written_out_sums(dtype):
    rng = np.random.default_rng(0)
    vectors = random_vectors(rng, 20_000, dtype)
    matrix = rng.normal(size=(3, 3))
    assert same_bits(rotate(vectors, matrix), rotate_reference(vectors, matrix))
    assert same_bits(rotate(vectors[::3], matrix), rotate_reference(vectors[::3], matrix))  # a strided view
    assert same_bits(dot3(vectors, matrix[0]), dot3_reference(vectors, matrix[0]))


def test_rotate_each_is_einsum():
    rng = np.random.default_rng(1)
    columns = 97
    matrices = rng.normal(size=(columns, 3, 3)).astype(np.float32)
    vectors = random_vectors(rng, 64 * columns)
    vectors[rng.random(len(vectors)) < 0.05] = -0.0
    swept = np.einsum("cij,rcj->rci", matrices, vectors.reshape(-1, columns, 3)).reshape(-1, 3)
    assert same_bits(rotate_each(vectors, matrices, np.arange(len(vectors)) % columns), swept)
    owner = rng.integers(0, columns, len(vectors))
    assert same_bits(rotate_each(vectors, matrices, owner), np.einsum("nij,nj->ni", matrices[owner], vectors))


def test_hit_attributes_on_a_rendered_frame(camera_cast):
    scene, directions, raw = camera_cast
    args = (raw["t_hit"], raw["primitive_ids"], raw["primitive_normals"], raw["primitive_uvs"], directions)
    assert np.isfinite(raw["t_hit"]).mean() < 0.99  # some sky
    for fast, reference in zip(hit_attributes(*args, scene.attributes, NO_HIT),
                               hit_attributes_reference(*args, scene.attributes)):
        assert same_bits(fast, reference)


def test_hit_attributes_on_random_hits():
    rng = np.random.default_rng(2)
    n, triangles = 50_000, 300
    attributes = rng.normal(size=(triangles + 1, 12)).astype(np.float32)
    attributes[:, 5] = rng.integers(0, NO_HIT, triangles + 1)
    attributes[-1] = 0.0
    t = rng.exponential(20.0, n).astype(np.float32)
    t[rng.random(n) < 0.2] = np.inf
    primitive = rng.integers(0, triangles, n).astype(np.uint32)
    primitive[~np.isfinite(t)] = np.iinfo(np.uint32).max
    directions = random_vectors(rng, n)
    normal = random_vectors(rng, n)
    grazing = rng.random(n) < 0.3  # normals all but perpendicular to the ray
    normal[grazing] = np.cross(directions[grazing], rng.normal(size=(grazing.sum(), 3))).astype(np.float32)
    bary = rng.random((n, 2)).astype(np.float32)
    args = (t, primitive, normal, bary, directions)
    for fast, reference in zip(hit_attributes(*args, attributes, NO_HIT), hit_attributes_reference(*args, attributes)):
        assert same_bits(fast, reference)


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
def test_noise_is_the_bilinear_numpy_form(dtype):
    rng = np.random.default_rng(3)
    u, v = (rng.normal(0, 300, 100_000).astype(dtype) for _ in range(2))
    u[:100] = np.round(u[:100])          # on cell corners
    v[100:200] = -0.0
    for cell in (0.055, 1.0, 90.0):
        assert same_bits(noise(u, v, cell), noise_reference(u, v, cell))
        assert same_bits(noise(u[::7] + 41.0, v[::7], cell * 0.45), noise_reference(u[::7] + 41.0, v[::7], cell * 0.45))


def test_diffuse_light_and_haze_are_the_numpy_forms():
    rng = np.random.default_rng(4)
    n = 50_000
    normal = random_vectors(rng, n)
    sun_direction = np.array([0.3, -0.2, 0.93], np.float32)
    normal[:1000] = np.cross(sun_direction, rng.normal(size=(1000, 3))).astype(np.float32)  # cos_sun ≈ ±0
    normal[1000:1010] = np.nan
    albedo = rng.random((n, 3)).astype(np.float32)
    sun = (rng.random(n) < 0.5).astype(np.float32)
    sky_light = np.where(rng.random(n) < 0.2, np.float32(0.3), np.float32(1.0)).astype(np.float32)
    rgb = [rng.random(3).astype(np.float32) for _ in range(3)]
    args = (albedo, normal, sun, sky_light, sun_direction, *rgb)
    colour = diffuse_light(*args)
    assert same_bits(colour, diffuse_light_reference(*args))
    transmission = np.exp(-rng.exponential(30.0, n).astype(np.float32) / np.float32(80.0))
    assert same_bits(hazed(colour.copy(), transmission, rgb[0]), hazed_reference(colour, transmission, rgb[0]))


def test_sensor_response_is_the_numpy_form():
    rng = np.random.default_rng(5)
    image = rng.exponential(0.5, (60, 80, 3)).astype(np.float32)
    image[0, :10, 0] = [0.0, -0.0, 1e-30, 4.0, 1e9, -1.0, 0.999, 1.0, 2.0, 3.999]  # the clips' corners
    gain = rng.uniform(0.5, 1.5, image.shape).astype(np.float32)
    tone = np.sqrt(np.linspace(0, 1, 4096, dtype=np.float32))
    sigma = np.sqrt(np.float32(0.004 ** 2) + np.float32(0.006 ** 2) * tone)
    field = rng.standard_normal((120, 160, 3), dtype=np.float32)
    window = field[7:67, 11:91]  # a view, as develop's noise window is
    args = (image, gain, tone, sigma, window, np.float32(1024.0))
    assert same_bits(sensor_response(*args), sensor_response_reference(*args))


def test_surface_rays_are_the_gathered_offsets():
    rng = np.random.default_rng(6)
    origin = np.array([3.5, -1.25, 1.73], np.float32)
    directions, normal = random_vectors(rng, 30_000), random_vectors(rng, 30_000)
    distance = rng.exponential(30.0, 30_000).astype(np.float32)
    distance[:50] = 0.0
    index = np.flatnonzero(rng.random(30_000) < 0.6)
    direction = np.array([0.1, -0.4, 0.91], np.float32)
    position = origin + directions * distance[:, None]
    rays = np.empty((len(index), 6), np.float32)
    rays[:, :3] = position[index] + normal[index] * np.float32(0.03)
    rays[:, 3:] = direction
    assert same_bits(surface_rays(origin, directions, distance, normal, index, direction, np.float32(0.03)), rays)


def test_sky_reflection_is_the_numpy_form(camera_cast):
    rng = np.random.default_rng(7)
    n = 60_000
    normal, view = random_vectors(rng, n), random_vectors(rng, n)
    normal[:2000] = np.cross(view[:2000], rng.normal(size=(2000, 3))).astype(np.float32)  # grazing: n·d ≈ ±0
    normal[2000:2010] = np.nan
    view[2010:2020] = -normal[2010:2020]          # head-on: n·d = −1 and beyond
    gloss = np.where(rng.random(n) < 0.4, rng.random(n), 0).astype(np.float32)
    gloss[:3] = [-0.0, 0.0, np.float32(1e-30)]
    colour = rng.exponential(0.5, (n, 3)).astype(np.float32)
    env_up, env_down = np.array([0.5, 0.6, 0.8], np.float32), np.array([0.2, 0.21, 0.23], np.float32)
    expected = sky_reflection_reference(colour, normal, view, gloss, env_up, env_down)
    assert same_bits(sky_reflection(colour.copy(), normal, view, gloss, env_up, env_down), expected)
    assert same_bits(sky_reflection(colour.copy(), normal, view, np.zeros(n, np.float32), env_up, env_down), colour)
    scene, directions, raw = camera_cast  # the normals and directions of a rendered frame
    normal = hit_attributes(raw["t_hit"], raw["primitive_ids"], raw["primitive_normals"], raw["primitive_uvs"],
                            directions, scene.attributes, NO_HIT)[0]
    gloss = np.where(rng.random(len(normal)) < 0.3, np.float32(0.45), np.float32(0)).astype(np.float32)
    colour = rng.random((len(normal), 3)).astype(np.float32)
    assert same_bits(sky_reflection(colour.copy(), normal, directions, gloss, env_up, env_down),
                     sky_reflection_reference(colour, normal, directions, gloss, env_up, env_down))


def random_hits(rng, n):
    """(material, uv, colour, param) of n random hits of every material, with uvs on tile, dash and window edges,
    in a strided uv view."""
    material = rng.integers(0, NO_HIT + 1, n).astype(np.uint8)
    wide = rng.uniform(-300, 300, (n, 4)).astype(np.float32)
    wide[:500, 0] = np.float32(0.35) * rng.integers(-50, 50, 500)            # paving joints
    wide[500:1000, 0] = np.float32(9.0) * rng.integers(-20, 20, 500) + 3.0   # lane dashes' ends
    wide[1000:1100, :] = 0.0
    wide[1100:1200, :] = -0.0
    uv = wide[:, ::2]
    colour = rng.random((n, 3)).astype(np.float32)
    param = np.stack([rng.choice([0.0, 0.5, 1.0, 2.8, 3.5], n), rng.choice([0.0, 0.5, 1.0, 2.0, 3.3], n)],
                     axis=1).astype(np.float32)
    return material, uv, colour, param


@pytest.mark.parametrize("detail", [True, False])
def test_surface_is_the_numpy_form(camera_cast, monkeypatch, detail):
    monkeypatch.setattr(textures, "DETAIL", detail)
    scene, directions, raw = camera_cast
    _, material, uv, colour, param = hit_attributes(raw["t_hit"], raw["primitive_ids"], raw["primitive_normals"],
                                                    raw["primitive_uvs"], directions, scene.attributes, NO_HIT)
    for hits in ((material, uv, colour, param), random_hits(np.random.default_rng(8), 40_000)):
        for with_albedo, wetness in ((True, 0.0), (True, 0.7), (False, 0.4)):
            got = surface(*hits, with_albedo=with_albedo, wetness=wetness)
            expected = surface_reference(*hits, with_albedo=with_albedo, wetness=wetness, detail=detail)
            for field, want in zip(("albedo", "reflectance", "glass", "gloss"), expected):
                assert (want is None and getattr(got, field) is None) or same_bits(getattr(got, field), want), field


def test_incidence_and_scan_points_are_the_numpy_forms(camera_cast):
    rng = np.random.default_rng(9)
    n = 50_000
    normal, directions = random_vectors(rng, n), random_vectors(rng, n)
    normal[:100] = -0.0
    sel = np.flatnonzero(rng.random(n) < 0.7)
    assert same_bits(incidence(normal, directions, sel), np.abs(np.einsum("ij,ij->i", normal[sel], directions[sel])))
    scene, camera_directions, raw = camera_cast  # the normals of a rendered frame
    normal = hit_attributes(raw["t_hit"], raw["primitive_ids"], raw["primitive_normals"], raw["primitive_uvs"],
                            camera_directions, scene.attributes, NO_HIT)[0]
    hit = np.flatnonzero(np.isfinite(raw["t_hit"]))
    assert same_bits(incidence(normal, camera_directions, hit),
                     np.abs(np.einsum("ij,ij->i", normal[hit], camera_directions[hit])))
    measured = rng.uniform(2, 120, len(sel)).astype(np.float32)
    intensity = rng.uniform(-0.2, 1.2, len(sel)).astype(np.float32)
    intensity[:12] = [-0.0, 0.0, np.nan, -1e-30, 1.0, 0.005, 0.015, 0.125, -0.004, 0.994999, 0.995, 1e-30]
    points = np.empty((len(sel), 4), np.float32)
    points[:, :3] = directions[sel] * measured[:, None]
    points[:, 3] = np.round(np.clip(intensity, 0, 1), 2)
    assert same_bits(scan_points(directions, sel, measured, intensity, np.float32(100)), points)


def test_ray_array_is_the_two_assignments():
    rng = np.random.default_rng(10)
    directions = random_vectors(rng, 20_000, np.float64)[:, ::-1].astype(np.float32)[::2]  # a strided view
    for origins in (np.array([1.5, -0.25, 1.73], np.float32), random_vectors(rng, len(directions)),
                    random_vectors(rng, len(directions), np.float64) * 1e3):
        rays = np.empty((len(directions), 6), np.float32)
        rays[:, :3] = origins
        rays[:, 3:] = directions
        assert same_bits(ray_array(origins, directions), rays)
