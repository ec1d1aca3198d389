"""Motion along the route: the ego vehicle's pose over time, and the road users that move between frames.

Moving road users ride "conveyors": a lane (or sidewalk strip) whose users all move at one speed, so
they never run into each other. A conveyor's users are drawn per block of its own coordinate
s = x − v·t, so the users present at time t depend only on (profile, seed, t).
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from cqp_env.sources.kitti.odometry import FRAME_RATE

from .actors import BODY_TYPES, CAR_COLOURS, CAR_COLOUR_WEIGHTS, CLOTH_COLOURS, SKIN_COLOURS
from .layout import LEFT, RIGHT, CrossSection, body_type_weights
from .meshes import poses as make_poses
from .profile import Profile
from .sensors import VELODYNE_HEIGHT
from .rng import generator

BLOCK = 60.0              # conveyor block length (m)
VIEW_BEHIND, VIEW_AHEAD = 130.0, 300.0


@dataclass(frozen=True)
class EgoMotion:
    """The ego vehicle: mean speed plus a slow speed oscillation, lateral weaving and small body vibrations."""

    speed: float
    lane_y: float
    surge: float          # amplitude (m) of the position oscillation around constant speed
    weave: float          # lateral amplitude (m)
    heading_wobble: float  # rad
    phase: float

    def x(self, t):
        return self.speed * t + self.surge * np.sin(2 * np.pi * t / 23.0 + self.phase)

    def pose(self, t: float) -> np.ndarray:
        """4×4 layout pose of the Velodyne at time t (s)."""
        return self.poses(np.array([t], dtype=np.float64))[0]

    def poses(self, t) -> np.ndarray:
        """K×4×4 layout poses of the Velodyne at the times t (s)."""
        y = self.lane_y + self.weave * np.sin(2 * np.pi * t / 17.0 + 2 * self.phase)
        dx = self.speed + self.surge * 2 * np.pi / 23.0 * np.cos(2 * np.pi * t / 23.0 + self.phase)
        dy = self.weave * 2 * np.pi / 17.0 * np.cos(2 * np.pi * t / 17.0 + 2 * self.phase)
        yaw = np.arctan2(dy, dx) + self.heading_wobble * np.sin(2 * np.pi * t / 7.0 + self.phase)
        pitch = np.radians(0.15) * np.sin(2 * np.pi * t / 1.3 + self.phase)
        roll = np.radians(0.1) * np.sin(2 * np.pi * t / 1.7 + 3 * self.phase)
        return make_poses(self.x(t), y, VELODYNE_HEIGHT, yaw, pitch, roll)


def ego_motion(profile: Profile, seed: int, section: CrossSection) -> EgoMotion:
    rng = generator(seed, "drive", 1)
    speed = profile.drive.speed.draw(rng)
    return EgoMotion(speed=speed, lane_y=section.ego_lane_y(), surge=0.08 * speed * 23.0 / (2 * np.pi),
                     weave=profile.drive.lateral_wobble.draw(rng),
                     heading_wobble=np.radians(profile.drive.heading_wobble_deg.draw(rng)),
                     phase=rng.uniform(0, 2 * np.pi))


@dataclass(frozen=True)
class Conveyor:
    """A strip of road users moving at one speed along x: kind, lateral y, speed, density, lane id."""

    kind: str            # "vehicle", "cyclist" or "pedestrian"
    y: float
    speed: float
    per_100m: float
    lane_id: int
    z: float = 0.0
    keep_clear: tuple = None   # (s0, s1) never occupied (the ego vehicle's place)
    lateral: float = 0.0       # lateral jitter (m) of users around y


@dataclass(frozen=True)
class Actor:
    """A road user at one instant: kind, world pose (4×4), walking/pedalling phase, appearance key, speed."""

    kind: str
    pose: np.ndarray
    phase: float
    look: tuple
    speed: float


def conveyors(profile: Profile, seed: int, section: CrossSection, ego: EgoMotion):
    """All conveyors of a drive: traffic lanes both ways, cyclists at both road edges, sidewalk strips."""
    rng = generator(seed, "traffic")
    t, p = profile.traffic, profile.people
    moving = t.moving_per_100m.draw(rng)
    out = []
    n, w = section.lanes, section.lane_width
    lane = 0
    for i in range(n):
        # right side lanes move with the ego (+x), left side lanes are oncoming (−x)
        y = -(i + 0.5) * w
        if i == n - 1:
            out.append(Conveyor("vehicle", y, ego.speed, t.ego_lane_per_100m.draw(rng), lane,
                                keep_clear=(-ego.surge - 12.0, ego.surge + 12.0)))
        else:
            delta = rng.uniform(2.5, 5.0) * rng.choice([-1, 1])
            out.append(Conveyor("vehicle", y, ego.speed + delta, moving, lane))
        lane += 1
        out.append(Conveyor("vehicle", (i + 0.5) * w, -ego.speed * rng.uniform(0.8, 1.3), moving, lane))
        lane += 1
    cyclists = p.cyclists_per_100m.draw(rng)
    for side in (RIGHT, LEFT):
        out.append(Conveyor("cyclist", side * (n * w - 0.45), -side * rng.uniform(4.0, 6.5), cyclists, lane))
        lane += 1
    rng = generator(seed, "people")
    walkers = p.pedestrians_per_100m.draw(rng)
    standing = p.standing.draw(rng)
    # people walk on the sidewalk between its kerb zone (lamps, signs, furniture) and the street trees,
    # or along the verge of a road without a sidewalk
    if section.sidewalk_width >= 1.0:
        near, far = 1.2, section.sidewalk_width - 1.1
        if far - near < 0.6:
            near, far = 0.3 * section.sidewalk_width, 0.7 * section.sidewalk_width
    else:
        near, far = 0.5, max(1.0, section.verge_width - 0.5)
    width = far - near
    strips = max(1, int(width // 1.6))
    for side in (RIGHT, LEFT):
        inner = section.edge(side) + near
        for j in range(strips):
            y = side * (inner + (j + 0.5) * width / strips)
            speed = rng.uniform(1.0, 1.6) * (1 if j % 2 == 0 else -1)
            out.append(Conveyor("pedestrian", y, speed, walkers * (1 - standing) / strips, lane,
                                z=section.kerb_height, lateral=0.3 * width / strips))
            lane += 1
        out.append(Conveyor("pedestrian", side * (inner + 0.5 * width), 0.0, walkers * standing, lane,
                            z=section.kerb_height, lateral=0.3 * width))
        lane += 1
    return out


class RoadUsers:
    """The drive's conveyors and the road users they carry; a block's users are drawn once and cached."""

    def __init__(self, profile: Profile, seed: int, section: CrossSection, ego: EgoMotion):
        self.profile, self.seed, self.ego = profile, seed, ego
        self.conveyors = conveyors(profile, seed, section, ego)
        self._body_types = body_type_weights(profile)
        self._users = lru_cache(maxsize=1024)(self._draw_users)  # per instance

    def at(self, t: float):
        """The road users within view of the ego vehicle at time t (s)."""
        x_ego = self.ego.x(t)
        found = []   # (conveyor, look, phase, x, y, yaw)
        for lane, c in enumerate(self.conveyors):
            if c.per_100m <= 0:
                continue
            s_lo, s_hi = x_ego - VIEW_BEHIND - c.speed * t, x_ego + VIEW_AHEAD - c.speed * t
            direction = 0.0 if c.speed > 0 else np.pi
            travelled = abs(c.speed) * t
            stride = 1.4 if c.kind == "pedestrian" else 2.1
            for block in range(int(np.floor(s_lo / BLOCK)), int(np.floor(s_hi / BLOCK)) + 1):
                for s, look, lateral, heading in self._users(lane, block):
                    x = s + c.speed * t
                    if x_ego - VIEW_BEHIND <= x <= x_ego + VIEW_AHEAD:
                        yaw = direction + heading if c.speed != 0 else heading
                        found.append((c, look, travelled / stride * np.pi + look[-1], x, c.y + lateral, yaw))
        if not found:
            return []
        placed = make_poses([f[3] for f in found], [f[4] for f in found], [f[0].z for f in found],
                            [f[5] for f in found], 0.0, 0.0)
        return [Actor(c.kind, p, phase, look, c.speed) for (c, look, phase, *_), p in zip(found, placed)]

    def _draw_users(self, lane: int, block: int):
        """The users of one block of one conveyor (cached per drive)."""
        c = self.conveyors[lane]
        rng = generator(self.seed, "traffic" if c.kind == "vehicle" else "people", c.lane_id, block)
        names, weights = self._body_types
        users = _block_users(rng, c, block, names, weights, self.profile.people.group_probability.draw(rng),
                             self.profile)
        if c.keep_clear is not None:
            users = [u for u in users if not (c.keep_clear[0] - 6 < u[0] < c.keep_clear[1] + 6)]
        return tuple(users)


def _block_users(rng, c: Conveyor, block: int, names, weights, group_p, profile):
    """(s, look, lateral offset, heading) of the users that a conveyor block holds."""
    start = block * BLOCK
    users = []
    spacing = 100.0 / c.per_100m
    if c.kind == "vehicle":  # bumper to bumper at least 1.5 m apart, all inside the block
        s, previous_half = start + 1.0, 0.0
        while True:
            body = names[rng.choice(len(names), p=weights)]
            half = BODY_TYPES[body][0] / 2
            s += rng.exponential(spacing) + previous_half + half + 1.5
            if s + half > start + BLOCK - 1.0:
                return users
            colour = int(rng.choice(len(CAR_COLOURS), p=CAR_COLOUR_WEIGHTS))
            users.append((s, (body, colour, rng.uniform(0, 6.3)), rng.normal(0, 0.12), rng.normal(0, 0.01)))
            previous_half = half
    s = start + rng.uniform(0, 10)
    while True:
        s += rng.exponential(spacing) + (2.5 if c.kind == "cyclist" else 0.8)
        if s >= start + BLOCK - 1.0:
            break
        size = 1
        if c.kind == "pedestrian" and rng.random() < group_p:
            size = int(round(rng.uniform(*_group_size(profile))))
        for member in range(size):
            look = (rng.uniform(1.5, 1.95), int(rng.integers(len(SKIN_COLOURS))), int(rng.integers(len(CLOTH_COLOURS))),
                    int(rng.integers(len(CLOTH_COLOURS))), rng.uniform(0, 6.3))
            heading = rng.uniform(0, 2 * np.pi) if c.speed == 0 else rng.normal(0, 0.05)
            offset = np.clip((member - (size - 1) / 2) * 0.6 + rng.normal(0, 0.1), -c.lateral - 0.1, c.lateral + 0.1)
            users.append((s + rng.uniform(-0.5, 0.5), look, offset if size > 1 else rng.uniform(-c.lateral, c.lateral),
                          heading))
        s += size * 0.6
    return users


def _group_size(profile):
    r = profile.people.group_size
    return r.lo, r.hi
