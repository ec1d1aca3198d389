"""Meshes of the static scenery: buildings, trees, hedges, and the street furniture of class `unknown`."""
from __future__ import annotations

import numpy as np

from .meshes import MeshBuilder, blob, box, cylinder, pose, prism

FACADE_TINTS = np.array([  # plaster and brick tints, scaled by the profile's facade brightness
    [1.0, 0.96, 0.88], [1.0, 1.0, 1.0], [0.92, 0.93, 0.95], [1.0, 0.92, 0.72], [1.0, 0.82, 0.70],
    [0.85, 0.90, 0.95], [0.75, 0.45, 0.35], [0.95, 0.85, 0.80], [0.62, 0.62, 0.58], [0.80, 0.84, 0.70],
    [0.55, 0.38, 0.30], [0.90, 0.80, 0.55]])  # … grey concrete, sage, dark brick, ochre
ROOF_COLOURS = np.array([[0.45, 0.18, 0.12], [0.30, 0.12, 0.10], [0.22, 0.22, 0.24], [0.35, 0.30, 0.28]])
FOLIAGE_COLOURS = np.array([[0.09, 0.16, 0.05], [0.12, 0.19, 0.06], [0.07, 0.13, 0.05], [0.14, 0.19, 0.07]])
SIGN_COLOURS = np.array([[0.75, 0.08, 0.06], [0.05, 0.20, 0.60], [0.85, 0.70, 0.05], [0.85, 0.85, 0.85]])


def building_mesh(rng, width, depth, height, floor_height, brightness, gabled, shop_front):
    """A building whose street facade is the plane y = 0, extending to y = depth, centred on x = 0.

    The facade texture draws windows from (floor height, window spacing) stored per triangle.
    """
    b = MeshBuilder()
    tint = FACADE_TINTS[rng.integers(len(FACADE_TINTS))] * brightness
    spacing = rng.uniform(1.8, 3.2)
    b.add(box(width, depth, height), "facade", tint, pose(0, depth / 2, 0), param=(floor_height, spacing))
    roof_colour = ROOF_COLOURS[rng.integers(len(ROOF_COLOURS))]
    if gabled:
        ridge = rng.uniform(2.5, 4.5)
        b.add(prism([(-depth / 2 - 0.4, 0), (depth / 2 + 0.4, 0), (0, ridge)], width + 0.4), "roof", roof_colour,
              pose(0, depth / 2, height, yaw=np.pi / 2))
    else:
        b.add(box(width + 0.3, depth + 0.3, 0.35), "roof", roof_colour * 0.8 + 0.1, pose(0, depth / 2, height))
    if shop_front:
        b.add(box(width - 1.0, 0.05, floor_height * 0.7), "shop_glass", (0.06, 0.08, 0.1), pose(0, -0.03, 0.3))
        b.add(box(width, 1.2, 0.1), "awning", SIGN_COLOURS[rng.integers(len(SIGN_COLOURS))] * 0.8,
              pose(0, -0.6, floor_height * 0.85))
    return b.build()


def tree_mesh(rng, height, conifer_share=0.2):
    """A tree: a tapered trunk and one to three lumpy crown blobs, or (a conifer) a cone of foliage."""
    b = MeshBuilder()
    trunk_h = height * rng.uniform(0.35, 0.5)
    radius = 0.08 + 0.02 * height
    b.add(cylinder(radius, trunk_h + height * 0.15, sides=7, top_radius=radius * 0.6), "trunk",
          np.array([0.25, 0.20, 0.15]) * rng.uniform(0.7, 1.2))
    crown_r = (height - trunk_h) * rng.uniform(0.4, 0.55)
    colour = FOLIAGE_COLOURS[rng.integers(len(FOLIAGE_COLOURS))] * rng.uniform(0.8, 1.2)
    if rng.random() < conifer_share:
        base = trunk_h * 0.4
        b.add(cylinder(crown_r * 0.75, height - base, sides=10, top_radius=0.05), "foliage", colour * 0.75,
              pose(0, 0, base))
        return b.build()
    for _ in range(rng.integers(1, 4)):
        offset = rng.normal(0, crown_r * 0.25, 3)
        r = crown_r * rng.uniform(0.7, 1.0)
        b.add(blob((r, r, r * rng.uniform(0.8, 1.1)), rng, roughness=0.22, lat=9, lon=14), "foliage", colour,
              pose(offset[0], offset[1], trunk_h + crown_r + offset[2] * 0.5))
    return b.build()


def hedge_mesh(rng, length, height):
    """A hedge along x: overlapping lumpy blobs."""
    b = MeshBuilder()
    colour = FOLIAGE_COLOURS[rng.integers(len(FOLIAGE_COLOURS))] * 0.8
    n = max(1, int(length / 1.2))
    for x in np.linspace(-length / 2 + 0.6, length / 2 - 0.6, n):
        b.add(blob((0.8, 0.45, height / 2), rng, roughness=0.12, lat=6, lon=10), "hedge", colour,
              pose(x, 0, height / 2))
    return b.build()


def lamp_mesh(rng, arm_side):
    """A street lamp: a pole with an arm reaching over the road (towards `arm_side` = ±1 in y) and a head."""
    b = MeshBuilder()
    h = rng.uniform(6.0, 8.5)
    grey = np.array([0.35, 0.36, 0.38]) * rng.uniform(0.7, 1.3)
    b.add(cylinder(0.09, h, sides=8, top_radius=0.06), "metal", grey)
    b.add(box(0.08, 1.5, 0.08), "metal", grey, pose(0, arm_side * 0.75, h - 0.1))
    b.add(box(0.3, 0.6, 0.15), "metal", grey * 0.8, pose(0, arm_side * 1.4, h - 0.2))
    return b.build()


def sign_mesh(rng, facing_yaw):
    """A sign post with a plate (round, square or rectangular) facing traffic."""
    b = MeshBuilder()
    h = rng.uniform(2.2, 3.0)
    b.add(cylinder(0.035, h, sides=6), "metal", (0.5, 0.5, 0.52))
    colour = SIGN_COLOURS[rng.integers(len(SIGN_COLOURS))]
    if rng.random() < 0.5:
        plate = cylinder(0.32, 0.03, sides=12)
        b.add(plate, "sign_face", colour, pose(0.05, 0, h - 0.3, yaw=facing_yaw, pitch=np.pi / 2))
    else:
        b.add(box(0.03, rng.uniform(0.5, 1.2), rng.uniform(0.5, 0.8)), "sign_face", colour,
              pose(0.05, 0, h - 0.6, yaw=facing_yaw))
    return b.build()


def furniture_mesh(rng):
    """A random piece of street furniture: bollard, bin, bench, advertising pillar, electrical box or bike stand."""
    b = MeshBuilder()
    kind = rng.choice(["bollard", "bin", "bench", "pillar", "box", "stand"], p=[0.25, 0.25, 0.15, 0.1, 0.15, 0.1])
    colour = np.array([0.25, 0.27, 0.25]) * rng.uniform(0.6, 1.8)
    if kind == "bollard":
        b.add(cylinder(0.08, 0.9, sides=8), "clutter", colour)
    elif kind == "bin":
        b.add(cylinder(0.3, rng.uniform(0.8, 1.1), sides=10), "clutter", colour * np.array([0.7, 1.1, 0.7]))
    elif kind == "bench":
        b.add(box(1.8, 0.5, 0.08), "clutter", (0.35, 0.25, 0.15), pose(0, 0, 0.42))
        b.add(box(1.8, 0.06, 0.45), "clutter", (0.35, 0.25, 0.15), pose(0, 0.25, 0.5))
        for x in (-0.8, 0.8):
            b.add(box(0.08, 0.45, 0.42), "metal", (0.2, 0.2, 0.2), pose(x, 0, 0))
    elif kind == "pillar":
        b.add(cylinder(0.6, 2.8, sides=14), "clutter", SIGN_COLOURS[rng.integers(len(SIGN_COLOURS))])
        b.add(cylinder(0.7, 0.3, sides=14, top_radius=0.2), "metal", (0.2, 0.25, 0.2), pose(0, 0, 2.8))
    elif kind == "box":
        b.add(box(0.8, 0.4, 1.2), "clutter", colour * 1.5)
    else:
        for x in np.linspace(-1.2, 1.2, 4):
            b.add(box(0.05, 0.6, 0.8), "metal", (0.55, 0.55, 0.57), pose(x, 0, 0))
    return b.build()


def fence_mesh(length, height=1.3):
    """A fence along x: posts every 2.5 m and two rails."""
    b = MeshBuilder()
    grey = (0.3, 0.3, 0.3)
    for x in np.arange(-length / 2, length / 2 + 0.01, 2.5):
        b.add(box(0.06, 0.06, height), "metal", grey, pose(x, 0, 0))
    for z in (0.35, height - 0.1):
        b.add(box(length, 0.04, 0.08), "metal", grey, pose(0, 0, z))
    return b.build()
