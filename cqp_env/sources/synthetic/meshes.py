"""Procedural triangle meshes with per-vertex texture coordinates (metres) and per-triangle material and colour."""
from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np

from .materials import MATERIAL_ID


@dataclass
class Mesh:
    """Triangles ready for ray casting: vertices V×3, uvs V×2, triangles T×3, and per triangle the material,
    the RGB albedo and two texture parameters (e.g. a facade's floor height and window spacing)."""

    vertices: np.ndarray
    uvs: np.ndarray
    triangles: np.ndarray
    material: np.ndarray
    colour: np.ndarray
    param: np.ndarray

    @staticmethod
    def concat(meshes) -> "Mesh":
        meshes = [m for m in meshes if len(m.triangles)]
        if not meshes:
            return Mesh(np.zeros((0, 3), np.float32), np.zeros((0, 2), np.float32), np.zeros((0, 3), np.uint32),
                        np.zeros(0, np.uint8), np.zeros((0, 3), np.float32), np.zeros((0, 2), np.float32))
        offsets = np.cumsum([0] + [len(m.vertices) for m in meshes[:-1]])
        return Mesh(np.concatenate([m.vertices for m in meshes]).astype(np.float32),
                    np.concatenate([m.uvs for m in meshes]).astype(np.float32),
                    np.concatenate([m.triangles + o for m, o in zip(meshes, offsets)]).astype(np.uint32),
                    np.concatenate([m.material for m in meshes]).astype(np.uint8),
                    np.concatenate([m.colour for m in meshes]).astype(np.float32),
                    np.concatenate([m.param for m in meshes]).astype(np.float32))

    def transformed(self, matrix) -> "Mesh":
        """The mesh moved by a 4×4 rigid transform."""
        matrix = np.asarray(matrix, dtype=np.float64)
        vertices = rotate(self.vertices.astype(np.float64), matrix[:3, :3]) + matrix[:3, 3]
        return Mesh(vertices.astype(np.float32), self.uvs, self.triangles, self.material, self.colour, self.param)


class MeshBuilder:
    """Collects primitives (each with a material name, an RGB albedo and an optional 4×4 pose) into one Mesh."""

    def __init__(self):
        self._parts = []

    def add(self, part, material: str, colour, pose=None, param=(0.0, 0.0)):
        vertices, uvs, triangles = part
        vertices = np.asarray(vertices, dtype=np.float64)
        if pose is not None:
            vertices = rotate(vertices, pose[:3, :3]) + pose[:3, 3]
        n = len(triangles)
        self._parts.append(Mesh(vertices.astype(np.float32), np.asarray(uvs, np.float32),
                                np.asarray(triangles, np.uint32), np.full(n, MATERIAL_ID[material], np.uint8),
                                np.tile(np.asarray(colour, np.float32), (n, 1)),
                                np.tile(np.asarray(param, np.float32), (n, 1))))

    def extend(self, mesh: Mesh):
        self._parts.append(mesh)

    def build(self) -> Mesh:
        return Mesh.concat(self._parts)


def rotate(vectors, matrix):
    """vectors (N×3) @ matrix.T for a 3×3 matrix, in one compiled pass: far faster than a BLAS call on N×3 arrays
    when the cores are busy, and free of threading; each entry sums its three products from the first."""
    return _rotated(vectors, np.asarray(matrix, dtype=vectors.dtype))


@numba.njit(cache=True, nogil=True)
def _rotated(vectors, m):
    out = np.empty((len(vectors), 3), vectors.dtype)
    for n in range(len(vectors)):
        x, y, z = vectors[n, 0], vectors[n, 1], vectors[n, 2]
        for i in range(3):
            out[n, i] = x * m[i, 0] + y * m[i, 1] + z * m[i, 2]
    return out


@numba.njit(cache=True, nogil=True)
def rotate_each(vectors, matrices, owner):
    """vectors[n] (N×3) rotated by matrices[owner[n]] (K×3×3), the products summed as np.einsum sums them: onto a
    zero, from the first (so that three products of -0.0 give +0.0)."""
    out = np.zeros((len(vectors), 3), vectors.dtype)
    for n in range(len(vectors)):
        m = matrices[owner[n]]
        x, y, z = vectors[n, 0], vectors[n, 1], vectors[n, 2]
        for i in range(3):
            out[n, i] = out[n, i] + x * m[i, 0] + y * m[i, 1] + z * m[i, 2]
    return out


def dot3(vectors, direction):
    """vectors (N×3) · direction (3,), in one compiled pass (see `rotate`)."""
    return _dotted(vectors, np.asarray(direction, dtype=vectors.dtype))


@numba.njit(cache=True, nogil=True)
def _dotted(vectors, d):
    out = np.empty(len(vectors), vectors.dtype)
    for n in range(len(vectors)):
        out[n] = vectors[n, 0] * d[0] + vectors[n, 1] * d[1] + vectors[n, 2] * d[2]
    return out


def _rotation_entries(yaw, pitch, roll):
    """Row-major entries of Rz(yaw)·Ry(pitch)·Rx(roll), for scalars or arrays."""
    cy, sy, cp, sp, cr, sr = np.cos(yaw), np.sin(yaw), np.cos(pitch), np.sin(pitch), np.cos(roll), np.sin(roll)
    return (cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr,
            sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr,
            -sp, cp * sr, cp * cr)


def pose(x=0.0, y=0.0, z=0.0, yaw=0.0, pitch=0.0, roll=0.0):
    """4×4 transform: rotate (roll about x, then pitch about y, then yaw about z), then translate."""
    r = _rotation_entries(yaw, pitch, roll)
    return np.array([[r[0], r[1], r[2], x], [r[3], r[4], r[5], y], [r[6], r[7], r[8], z], [0.0, 0.0, 0.0, 1.0]],
                    dtype=np.float64)


def poses(x, y, z, yaw, pitch, roll):
    """K×4×4 transforms of `pose` for arrays (or scalars) of the six parameters."""
    x, y, z, yaw, pitch, roll = np.broadcast_arrays(*[np.atleast_1d(np.asarray(v, dtype=np.float64))
                                                      for v in (x, y, z, yaw, pitch, roll)])
    matrix = np.zeros(x.shape + (4, 4))
    matrix[..., :3, :3] = np.stack(_rotation_entries(yaw, pitch, roll), axis=-1).reshape(x.shape + (3, 3))
    matrix[..., :3, 3] = np.stack([x, y, z], axis=-1)
    matrix[..., 3, 3] = 1.0
    return matrix


_BOX_FACES = np.array([  # corner indices of the 6 faces of a unit cube, and the uv axes of each face
    [0, 1, 3, 2], [4, 6, 7, 5], [0, 4, 5, 1], [2, 3, 7, 6], [0, 2, 6, 4], [1, 5, 7, 3]])
_BOX_UV_AXES = [(1, 2), (1, 2), (0, 2), (0, 2), (0, 1), (0, 1)]


def box(sx, sy, sz):
    """Axis-aligned box, centred in x and y, standing on z = 0; uv in metres on each face."""
    corners = np.array([[x, y, z] for x in (-0.5, 0.5) for y in (-0.5, 0.5) for z in (0.0, 1.0)])
    corners *= (sx, sy, sz)
    vertices = corners[_BOX_FACES].reshape(-1, 3)
    uvs = np.concatenate([corners[face][:, axes] for face, axes in zip(_BOX_FACES, _BOX_UV_AXES)])
    quads = np.arange(24).reshape(6, 4)
    triangles = np.concatenate([quads[:, [0, 1, 2]], quads[:, [0, 2, 3]]])
    return vertices, uvs, triangles


def quad(x0, y0, x1, y1, z=0.0, u_origin=0.0, max_length=np.inf):
    """Horizontal rectangle [x0, x1] × [y0, y1] at height z, cut along x into pieces no longer than
    `max_length` (so that it can follow a bending road); uv = (x − u_origin, y)."""
    pieces = max(1, int(np.ceil((x1 - x0) / max_length)))
    xs = np.linspace(x0, x1, pieces + 1)
    vertices = np.concatenate([np.column_stack([xs, np.full(pieces + 1, y), np.full(pieces + 1, z)]) for y in (y0, y1)])
    uvs = vertices[:, :2] - (u_origin, 0.0)
    i = np.arange(pieces)
    top = pieces + 1 + i
    triangles = np.vstack([np.column_stack([i, i + 1, top + 1]), np.column_stack([i, top + 1, top])])
    return vertices, uvs, triangles


def prism(profile_xz, width):
    """A side profile polygon (x, z), star-shaped from its centroid, extruded over y ∈ [−width/2, width/2]."""
    profile = np.asarray(profile_xz, dtype=np.float64)
    n = len(profile)
    centre = profile.mean(axis=0)
    ring = np.vstack([profile, centre])
    half = width / 2
    left = np.column_stack([ring[:, 0], np.full(n + 1, half), ring[:, 1]])
    right = np.column_stack([ring[:, 0], np.full(n + 1, -half), ring[:, 1]])
    idx = np.arange(n)
    cap = np.column_stack([np.full(n, n), idx, (idx + 1) % n])
    # perimeter: one quad per profile edge, with its own vertices so that the uv runs along the edge
    a, b = profile, np.roll(profile, -1, axis=0)
    edge_len = np.linalg.norm(b - a, axis=1)
    arc = np.concatenate([[0], np.cumsum(edge_len)[:-1]])
    side = np.concatenate([
        np.column_stack([a[:, 0], np.full(n, half), a[:, 1]]), np.column_stack([b[:, 0], np.full(n, half), b[:, 1]]),
        np.column_stack([b[:, 0], np.full(n, -half), b[:, 1]]), np.column_stack([a[:, 0], np.full(n, -half), a[:, 1]])])
    side_uv = np.concatenate([np.column_stack([arc, np.full(n, half)]), np.column_stack([arc + edge_len, np.full(n, half)]),
                              np.column_stack([arc + edge_len, np.full(n, -half)]), np.column_stack([arc, np.full(n, -half)])])
    base = 2 * (n + 1)
    q = base + np.column_stack([idx, n + idx, 2 * n + idx, 3 * n + idx])
    vertices = np.vstack([left, right, side])
    uvs = np.vstack([ring, ring, side_uv])
    triangles = np.vstack([cap, cap[:, [0, 2, 1]] + n + 1, q[:, [0, 1, 2]], q[:, [0, 2, 3]]])
    return vertices, uvs, triangles


def cylinder(radius, height, sides=8, top_radius=None, caps=True):
    """Vertical (truncated) cylinder on z = 0; uv = (arc length, z)."""
    top = radius if top_radius is None else top_radius
    angles = np.linspace(0, 2 * np.pi, sides + 1)
    ring = np.column_stack([np.cos(angles), np.sin(angles)])
    bottom = np.column_stack([ring * radius, np.zeros(sides + 1)])
    upper = np.column_stack([ring * top, np.full(sides + 1, height)])
    vertices = [bottom, upper]
    uvs = [np.column_stack([angles * radius, np.zeros(sides + 1)]), np.column_stack([angles * radius, np.full(sides + 1, height)])]
    i = np.arange(sides)
    triangles = [np.column_stack([i, i + 1, sides + 1 + i + 1]), np.column_stack([i, sides + 2 + i, sides + 1 + i])]
    if caps:
        start = 2 * (sides + 1)
        vertices.append([[0, 0, 0], [0, 0, height]])
        uvs.append([[0, 0], [0, 0]])
        triangles += [np.column_stack([np.full(sides, start), i + 1, i]),
                      np.column_stack([np.full(sides, start + 1), sides + 1 + i, sides + 2 + i])]
    return np.vstack(vertices), np.vstack(uvs), np.vstack(triangles)


def blob(radii, rng, roughness=0.15, lat=8, lon=12):
    """A lumpy ellipsoid centred on the origin (tree crowns, hedges, heads); uv = (longitude, latitude) in metres."""
    theta = np.linspace(0, np.pi, lat + 1)
    phi = np.linspace(0, 2 * np.pi, lon + 1)
    t, p = np.meshgrid(theta, phi, indexing="ij")
    bump = 1 + roughness * rng.uniform(-1, 1, size=t.shape)
    bump[:, -1] = bump[:, 0]
    bump[0, :], bump[-1, :] = bump[0, 0], bump[-1, 0]
    rx, ry, rz = radii
    vertices = np.column_stack([(rx * bump * np.sin(t) * np.cos(p)).ravel(), (ry * bump * np.sin(t) * np.sin(p)).ravel(),
                                (rz * bump * np.cos(t)).ravel()])
    uvs = np.column_stack([(p * max(rx, ry)).ravel(), (t * rz).ravel()])
    i, j = np.meshgrid(np.arange(lat), np.arange(lon), indexing="ij")
    a = (i * (lon + 1) + j).ravel()
    b, c, d = a + 1, a + lon + 1, a + lon + 2
    triangles = np.vstack([np.column_stack([a, c, d]), np.column_stack([a, d, b])])
    return vertices, uvs, triangles
