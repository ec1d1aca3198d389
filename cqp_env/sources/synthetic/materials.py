"""Surface materials of the simulated world: semantic class, texture, laser reflectance and gloss of each."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cqp_env.core.classes import BUILDING, GROUND, PEDESTRIAN, SKY, UNKNOWN, VEGETATION, VEHICLE


@dataclass(frozen=True)
class Material:
    """One material: ground-truth class, laser reflectance in [0,1], glass (laser often passes), gloss, and
    the mean depth (m) at which the laser returns from inside it (leaves: returns come from within the crown)."""

    name: str
    cls: int
    reflectance: float
    glass: bool = False
    gloss: float = 0.0
    penetration: float = 0.0


MATERIALS = (
    Material("road", GROUND, 0.3),
    Material("kerb", GROUND, 0.38),
    Material("sidewalk", GROUND, 0.34),
    Material("grass", VEGETATION, 0.45),
    Material("facade", BUILDING, 0.35),
    Material("shop_glass", BUILDING, 0.06, glass=True, gloss=0.5),
    Material("roof", BUILDING, 0.25),
    Material("trunk", VEGETATION, 0.32),
    Material("foliage", VEGETATION, 0.4, penetration=0.5),
    Material("hedge", VEGETATION, 0.4, penetration=0.15),
    Material("paint", VEHICLE, 0.22, gloss=0.35),
    Material("car_glass", VEHICLE, 0.05, glass=True, gloss=0.6),
    Material("tyre", VEHICLE, 0.06),
    Material("car_light", VEHICLE, 0.9, gloss=0.4),
    Material("skin", PEDESTRIAN, 0.3),
    Material("cloth", PEDESTRIAN, 0.3),
    Material("bike", PEDESTRIAN, 0.25, gloss=0.2),
    Material("metal", UNKNOWN, 0.45, gloss=0.25),
    Material("sign_face", UNKNOWN, 0.95),
    Material("clutter", UNKNOWN, 0.3),
    Material("plaza", GROUND, 0.34),
    Material("awning", BUILDING, 0.3),
)
MATERIAL_ID = {m.name: i for i, m in enumerate(MATERIALS)}
MATERIAL_CLASS = np.array([m.cls for m in MATERIALS] + [SKY], dtype=np.uint8)  # last entry: no hit
# per material id, with a last entry for rays that hit nothing
MATERIAL_REFLECTANCE = np.array([m.reflectance for m in MATERIALS] + [0.0], dtype=np.float32)
MATERIAL_GLASS = np.array([m.glass for m in MATERIALS] + [False])
MATERIAL_GLOSS = np.array([m.gloss for m in MATERIALS] + [0.0], dtype=np.float32)
MATERIAL_PENETRATION = np.array([m.penetration for m in MATERIALS] + [0.0], dtype=np.float32)
NO_HIT = len(MATERIALS)
