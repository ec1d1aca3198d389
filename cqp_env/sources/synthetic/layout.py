"""The street along the route: its cross-section, districts, and the static scenery of each road chunk.

The road runs along world +x (y left, z up, road surface z = 0). The world is cut into chunks of
CHUNK_LENGTH metres; chunk k's scenery depends only on (profile, seed, k), so any frame can be built
alone. Layout knobs of the profile are drawn once per district of DISTRICT_CHUNKS chunks.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from .actors import BODY_TYPES, CAR_COLOURS, CAR_COLOUR_WEIGHTS, vehicle_mesh
from .meshes import Mesh, MeshBuilder, box, pose, quad
from .profile import Profile
from .scenery import building_mesh, fence_mesh, furniture_mesh, hedge_mesh, lamp_mesh, sign_mesh, tree_mesh
from .rng import generator

CHUNK_LENGTH = 36.0          # multiple of the 9 m lane-marking period
DISTRICT_CHUNKS = 8
UV_PERIOD = 3600.0           # ground uv wrap (a multiple of CHUNK_LENGTH) that keeps float32 uvs precise
SIDE_EXTENT = 80.0           # the frontage ground reaches this far from the road axis
PIECE, FAR_PIECE = 6.0, 25.0  # longest straight piece of ground along the road (near / beyond the chunks)
RIGHT, LEFT = -1, 1


@dataclass(frozen=True)
class CrossSection:
    """The street's cross-section, fixed for a drive: lanes, parking strips, kerb, sidewalk and verge."""

    lanes: int
    lane_width: float
    markings: bool
    parking: tuple          # (right, left): a parking strip on that side
    parking_width: float
    kerb_height: float
    sidewalk_width: float
    verge_width: float

    def edge(self, side: int) -> float:
        """|y| of the kerb line on a side (RIGHT or LEFT)."""
        return self.lanes * self.lane_width + self.parking_width * self.parking[side == LEFT]

    def ego_lane_y(self) -> float:
        """y of the centre of the rightmost lane, where the ego vehicle drives."""
        return -(self.lanes - 0.5) * self.lane_width


def cross_section(profile: Profile, seed: int) -> CrossSection:
    """Draw the drive's street cross-section from the profile."""
    rng = generator(seed, "drive")
    s = profile.street
    return CrossSection(
        lanes=s.lanes_per_direction, lane_width=max(2.5, s.lane_width.draw(rng)), markings=s.lane_markings,
        parking=(bool(rng.random() < s.parking.draw(rng)), bool(rng.random() < s.parking.draw(rng))),
        parking_width=s.parking_width.draw(rng), kerb_height=s.kerb_height.draw(rng),
        sidewalk_width=s.sidewalk_width.draw(rng), verge_width=s.verge_width.draw(rng))


@dataclass(frozen=True)
class District:
    """Layout knobs drawn for one district (DISTRICT_CHUNKS chunks)."""

    frontage: float
    floors: tuple
    floor_height: tuple
    building_width: tuple
    setback: tuple
    gabled: float
    shop_front: float
    brightness: tuple
    trees: float
    tree_height: tuple
    hedges: float
    background_trees: float
    parked: float
    lamps: float
    signs: float
    furniture: float
    fence: float
    side_street: float
    paved_frontage: float


def district(profile: Profile, seed: int, index: int) -> District:
    """Draw the layout knobs of district `index`."""
    rng = generator(seed, "district", index)
    b, v, c = profile.buildings, profile.vegetation, profile.clutter

    def sub(r):  # a sub-range of a knob's range for this district
        lo, hi = sorted((r.draw(rng), r.draw(rng)))
        return lo, hi

    return District(
        frontage=b.frontage.draw(rng), floors=sub(b.floors), floor_height=sub(b.floor_height),
        building_width=sub(b.width), setback=sub(b.setback), gabled=b.gabled_roof.draw(rng),
        shop_front=b.shop_front.draw(rng), brightness=sub(b.brightness), trees=v.trees_per_100m.draw(rng),
        tree_height=sub(v.tree_height), hedges=v.hedges_per_100m.draw(rng),
        background_trees=v.background_trees_per_100m.draw(rng), parked=profile.traffic.parked_per_100m.draw(rng),
        lamps=c.lamps_per_100m.draw(rng), signs=c.signs_per_100m.draw(rng), furniture=c.objects_per_100m.draw(rng),
        fence=c.fence.draw(rng), side_street=profile.street.side_street.draw(rng),
        paved_frontage=profile.street.paved_frontage.draw(rng))


def body_type_weights(profile: Profile, parked: bool = False):
    """(names, probabilities) of vehicle body types (buses only in moving traffic)."""
    names = [n for n in BODY_TYPES if not (parked and n == "bus")]
    weights = np.array([getattr(profile.traffic, n) for n in names], dtype=float)
    if weights.sum() <= 0:
        raise ValueError(f"profile {profile.name}: traffic body-type weights must not all be zero")
    return names, weights / weights.sum()


def random_vehicle(rng, profile: Profile):
    """(mesh, length) of a parked vehicle of a random body type and paint."""
    names, weights = body_type_weights(profile, parked=True)
    body = names[rng.choice(len(names), p=weights)]
    colour = CAR_COLOURS[rng.choice(len(CAR_COLOURS), p=CAR_COLOUR_WEIGHTS)] * rng.uniform(0.9, 1.1)
    return vehicle_mesh(body, colour), BODY_TYPES[body][0]


def _positions(rng, per_100m, x0, x1, min_gap):
    """Sorted positions along [x0, x1] at a mean density, at least `min_gap` apart."""
    if x1 <= x0:
        return []
    n = rng.poisson(per_100m * (x1 - x0) / 100.0)
    xs = np.sort(rng.uniform(x0, x1, n))
    keep = []
    for x in xs:
        if not keep or x - keep[-1] >= min_gap:
            keep.append(x)
    return keep


class ChunkBuilder:
    """Builds the static scenery Mesh of chunk k, in coordinates relative to `origin_x` (float32-safe)."""

    def __init__(self, profile: Profile, seed: int):
        self.profile, self.seed = profile, seed
        self.section = cross_section(profile, seed)
        # per-instance caches (a class-level lru_cache would keep every builder alive)
        self.district = lru_cache(maxsize=64)(self._district)
        self.chunk = lru_cache(maxsize=48)(self._chunk)

    def _district(self, index: int) -> District:
        return district(self.profile, self.seed, index)

    def side_street(self, k: int):
        """(x0, x1) of the side street crossing chunk k, or None."""
        rng = generator(self.seed, "chunk", k, 99)
        if rng.random() >= self.district(k // DISTRICT_CHUNKS).side_street:
            return None
        width = 2 * self.section.lane_width + 2 * rng.uniform(1.5, 3.0)
        start = k * CHUNK_LENGTH + rng.uniform(4.0, CHUNK_LENGTH - width - 4.0)
        return start, start + width

    def _chunk(self, k: int) -> Mesh:
        """Scenery of chunk k in world coordinates relative to x = k·CHUNK_LENGTH."""
        rng = generator(self.seed, "chunk", k)
        d = self.district(k // DISTRICT_CHUNKS)
        sec = self.section
        x0, x1 = 0.0, CHUNK_LENGTH
        base = k * CHUNK_LENGTH
        u0 = -(base % UV_PERIOD)  # ground uv = (world x mod UV_PERIOD, y)
        b = MeshBuilder()
        gap = self.side_street(k)
        gap = None if gap is None else (gap[0] - base, gap[1] - base)
        road_param = (sec.lane_width, sec.lanes if sec.markings else 0)
        b.add(quad(x0, -sec.edge(RIGHT), x1, sec.edge(LEFT), 0.0, u_origin=u0, max_length=PIECE), "road", (0.26, 0.26, 0.27),
              param=road_param)
        # the ground under everything, seen only through gaps at kerb ends
        b.add(quad(x0, -SIDE_EXTENT, x1, SIDE_EXTENT, -0.02, u_origin=u0, max_length=PIECE), "road", (0.2, 0.2, 0.2))
        spans = [(x0, x1)] if gap is None else [(x0, gap[0]), (gap[1], x1)]
        for side in (RIGHT, LEFT):
            self._side(b, rng, d, side, spans, gap, u0)
        return b.build()

    def _side(self, b, rng, d, side, spans, gap, u0):
        sec = self.section
        edge, h = sec.edge(side), sec.kerb_height
        walk = edge + sec.sidewalk_width
        verge = walk + sec.verge_width
        paved = rng.random() < d.paved_frontage
        sidewalk_colour = np.array([0.5, 0.5, 0.5]) * rng.uniform(0.8, 1.15) * (1, rng.uniform(0.92, 1.0), rng.uniform(0.85, 1.0))

        def band(a, c, z, material, colour, xa, xb):
            lo, hi = sorted((side * a, side * c))
            b.add(quad(xa, lo, xb, hi, z, u_origin=u0, max_length=PIECE), material, colour)

        for xa, xb in spans:
            if xb - xa < 0.5:
                continue
            if h > 0:
                cuts = np.linspace(xa, xb, int(np.ceil((xb - xa) / PIECE)) + 1)
                for ka, kb in zip(cuts[:-1], cuts[1:]):
                    b.add(box(kb - ka, 0.2, h), "kerb", (0.55, 0.55, 0.55), pose((ka + kb) / 2, side * (edge + 0.1), 0))
            if sec.sidewalk_width > 0.2:
                band(edge + 0.2, walk, h, "sidewalk", sidewalk_colour, xa, xb)
            if sec.verge_width > 0:
                band(walk, verge, h, "grass", (0.2, 0.32, 0.1), xa, xb)
            band(verge, SIDE_EXTENT, h, "sidewalk" if paved else "grass",
                 sidewalk_colour * 0.9 if paved else (0.22, 0.32, 0.12), xa, xb)
        if gap is not None:
            road_param = (sec.lane_width, 0)
            lo, hi = sorted((side * edge, side * SIDE_EXTENT))
            b.add(quad(gap[0], lo, gap[1], hi, 0.0, u_origin=u0), "road", (0.26, 0.26, 0.27), param=road_param)
            if h > 0:
                for x in gap:
                    b.add(box(0.2, SIDE_EXTENT - edge, h), "kerb", (0.55, 0.55, 0.55),
                          pose(x, side * (edge + SIDE_EXTENT) / 2, 0))
        facing = 0.0 if side == RIGHT else np.pi  # parked cars face the direction of their side's traffic
        for xa, xb in spans:
            footprints = self._buildings(b, rng, d, side, xa, xb, verge)
            self._vegetation(b, rng, d, side, xa, xb, walk, verge, footprints)
            self._furniture(b, rng, d, side, xa, xb, edge, walk)
            if sec.parking[side == LEFT] and d.parked > 0:
                self._parked(b, rng, d, side, xa, xb, facing)

    def _parked(self, b, rng, d, side, xa, xb, facing):
        """Vehicles along the parking strip, bumper to bumper at least 0.6 m apart."""
        sec = self.section
        y = side * (sec.lanes * sec.lane_width + sec.parking_width / 2)
        mean_gap = max(0.5, 100.0 / d.parked - 4.6)
        x = xa + 0.5 + rng.exponential(mean_gap)
        while True:
            car, length = random_vehicle(rng, self.profile)
            if x + length > xb - 0.5:
                return
            b.extend(car.transformed(pose(x + length / 2, y + rng.normal(0, 0.1), 0, yaw=facing + rng.normal(0, 0.03))))
            x += length + 0.6 + rng.exponential(mean_gap)

    def _buildings(self, b, rng, d, side, xa, xb, verge):
        """Place buildings (and fences in the gaps) along [xa, xb]; returns their footprints
        (x0, x1, |y| of the facade, |y| of the back)."""
        x = xa + rng.uniform(0, 3)
        h = self.section.kerb_height
        footprints = []
        while x < xb - 4:
            width = min(rng.uniform(*d.building_width), xb - x)
            if rng.random() < d.frontage and width > 4:
                setback = rng.uniform(*d.setback)
                floor_h = rng.uniform(*d.floor_height)
                floors = int(round(rng.uniform(*d.floors)))
                depth = rng.uniform(9, 16)
                mesh = building_mesh(rng, width, depth, floors * floor_h + rng.uniform(0.3, 1.0), floor_h,
                                     rng.uniform(*d.brightness), rng.random() < d.gabled, rng.random() < d.shop_front)
                yaw = 0.0 if side == LEFT else np.pi
                b.extend(mesh.transformed(pose(x + width / 2, side * (verge + setback), h, yaw=yaw)))
                footprints.append((x, x + width, verge + setback, verge + setback + depth))
                x += width + (0 if rng.random() < 0.6 else rng.uniform(1, 5))
            else:
                if width > 3 and rng.random() < d.fence:
                    b.extend(fence_mesh(width - 0.5).transformed(pose(x + width / 2, side * (verge + 0.3), h)))
                x += width
        return footprints

    def _vegetation(self, b, rng, d, side, xa, xb, walk, verge, footprints):
        """Street trees on the verge or sidewalk, hedges along the frontage and trees in the fields,
        keeping clear of the buildings' footprints."""

        def clear(x, y_near, y_far, margin):
            return all(x < x0 - margin or x > x1 + margin or y_far < f0 - margin or y_near > f1 + margin
                       for x0, x1, f0, f1 in footprints)

        h = self.section.kerb_height
        tree_y = (walk + verge) / 2 if verge - walk > 1.2 else walk - 0.5
        for x in _positions(rng, d.trees, xa + 1, xb - 1, 5.0):
            b.extend(tree_mesh(rng, rng.uniform(*d.tree_height)).transformed(
                pose(x, side * (tree_y + rng.normal(0, 0.1)), h, yaw=rng.uniform(0, 2 * np.pi))))
        for x in _positions(rng, d.hedges, xa + 3, xb - 3, 8.0):
            length, height = rng.uniform(3, 8), rng.uniform(0.8, 1.8)
            if clear(x, verge, verge + 1.2, length / 2):
                b.extend(hedge_mesh(rng, length, height).transformed(pose(x, side * (verge + 0.6), h)))
        for x in _positions(rng, d.background_trees, xa + 1, xb - 1, 2.0):
            y, height = rng.uniform(verge + 8, SIDE_EXTENT - 5), rng.uniform(*d.tree_height) * 1.2
            if clear(x, y, y, 0.3 * height):
                b.extend(tree_mesh(rng, height).transformed(pose(x, side * y, h, yaw=rng.uniform(0, 6.3))))

    def _furniture(self, b, rng, d, side, xa, xb, edge, walk):
        h = self.section.kerb_height
        for x in _positions(rng, d.lamps, xa + 0.5, xb - 0.5, 10.0):
            b.extend(lamp_mesh(rng, -side).transformed(pose(x, side * (edge + 0.5), h)))
        facing = np.pi if side == RIGHT else 0.0  # plates face oncoming traffic on their side
        for x in _positions(rng, d.signs, xa + 0.5, xb - 0.5, 4.0):
            b.extend(sign_mesh(rng, facing).transformed(pose(x, side * (edge + 0.45), h)))
        for x in _positions(rng, d.furniture, xa + 1, xb - 1, 2.5):
            y = side * rng.uniform(edge + 0.5, min(edge + 1.0, max(edge + 0.6, walk - 0.5)))  # kerb zone
            b.extend(furniture_mesh(rng).transformed(pose(x, y, h, yaw=rng.choice([0.0, np.pi / 2]))))


def far_ground(section: CrossSection, x_start: float, x_end: float, origin_x: float, with_road: bool = True) -> Mesh:
    """Fields to the horizon along [x_start, x_end], relative to origin_x: from the kerbs outwards with the
    road between them (beyond the built chunks), or from SIDE_EXTENT outwards (beside them)."""
    b = MeshBuilder()
    xa, xb = x_start - origin_x, x_end - origin_x
    u0 = -(x_start % UV_PERIOD) + xa
    if with_road:
        b.add(quad(xa, -section.edge(RIGHT), xb, section.edge(LEFT), 0.0, u_origin=u0, max_length=FAR_PIECE),
              "road", (0.26, 0.26, 0.27), param=(section.lane_width, section.lanes if section.markings else 0))
    for side in (RIGHT, LEFT):
        inner = section.edge(side) if with_road else SIDE_EXTENT
        lo, hi = sorted((side * inner, side * 3000.0))
        b.add(quad(xa, lo, xb, hi, section.kerb_height, u_origin=u0, max_length=FAR_PIECE), "grass", (0.22, 0.3, 0.12))
    return b.build()
