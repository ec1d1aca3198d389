"""Scene profiles: the knobs of the simulated world (class mix, lighting, sensors), loaded from YAML and validated.

A knob written as a number is fixed; written as ``[lo, hi]`` it is drawn uniformly per *district*
(a stretch of road, layout knobs) or per drive (lighting, camera, lidar knobs). A profile may start
from another one with ``extends: <name or path>`` and override only some knobs.
"""
from __future__ import annotations

import hashlib
from dataclasses import MISSING, dataclass, field, fields
from pathlib import Path

import yaml

PROFILE_DIR = Path(__file__).with_name("profiles")


class ProfileError(ValueError):
    """A profile file is malformed; the message names the file, the key path and the bad value."""


@dataclass(frozen=True)
class Range:
    """A knob's value: fixed when lo == hi, else drawn uniformly from [lo, hi]."""

    lo: float
    hi: float

    def draw(self, rng) -> float:
        return self.lo if self.lo == self.hi else float(rng.uniform(self.lo, self.hi))


def _knob(lo, hi=None):
    return field(default_factory=lambda: Range(lo, lo if hi is None else hi))


def _share(lo, hi=None):
    """A knob that is a probability or a share: its values must lie in [0, 1]."""
    return field(default_factory=lambda: Range(lo, lo if hi is None else hi), metadata={"share": True})


@dataclass(frozen=True)
class Drive:
    """The ego vehicle: speed along the road (m/s) and how much the driver weaves (m, deg)."""

    speed: Range = _knob(10.0)
    lateral_wobble: Range = _knob(0.15)
    heading_wobble_deg: Range = _knob(0.6)


@dataclass(frozen=True)
class Street:
    """Cross-section of the street: lanes, parking strips, kerbs, sidewalks, grass verges, side streets."""

    bend: Range = _knob(0.0015)             # largest curvature of the road's centre line (1/m; 0 = straight)
    lanes_per_direction: int = 1
    lane_width: Range = _knob(3.3)
    lane_markings: bool = True
    parking: Range = _share(0.5)            # probability that a side of a district has a parking strip
    parking_width: Range = _knob(2.2)
    kerb_height: Range = _knob(0.13)
    sidewalk_width: Range = _knob(2.5, 4.0)
    verge_width: Range = _knob(0.0, 1.5)    # grass strip between sidewalk and frontage
    side_street: Range = _share(0.1)         # probability that a chunk holds a side street
    paved_frontage: Range = _share(0.5)      # probability that the frontage strip is paved, else grass


@dataclass(frozen=True)
class Buildings:
    """Facades along both sides: how much frontage they cover, size, setback and style."""

    frontage: Range = _share(0.8)            # share of a side's length covered by buildings
    floors: Range = _knob(3, 5)
    floor_height: Range = _knob(3.0, 3.3)
    width: Range = _knob(10.0, 22.0)
    setback: Range = _knob(0.0, 3.0)
    gabled_roof: Range = _share(0.1)         # probability of a gabled roof
    shop_front: Range = _share(0.4)          # probability of a glazed ground floor
    brightness: Range = _knob(0.45, 0.8)    # albedo of facade plaster


@dataclass(frozen=True)
class Vegetation:
    """Trees, hedges and the background fields (all class vegetation, as are grass verges)."""

    trees_per_100m: Range = _knob(3.0)
    tree_height: Range = _knob(5.0, 11.0)
    hedges_per_100m: Range = _knob(1.0)
    background_trees_per_100m: Range = _knob(0.0)  # trees in the fields behind the frontage


@dataclass(frozen=True)
class Traffic:
    """Parked and moving vehicles and their body types (weights need not sum to one)."""

    parked_per_100m: Range = _knob(8.0)     # per parking strip
    moving_per_100m: Range = _knob(2.0)     # per lane
    ego_lane_per_100m: Range = _knob(0.8)   # vehicles ahead of and behind the ego vehicle, in its lane
    sedan: float = 0.35
    hatchback: float = 0.25
    wagon: float = 0.15
    suv: float = 0.1
    van: float = 0.1
    truck: float = 0.05
    bus: float = 0.0


@dataclass(frozen=True)
class People:
    """Pedestrians (walking, standing, in groups) on sidewalks and plazas, and cyclists on the road."""

    pedestrians_per_100m: Range = _knob(3.0)   # per sidewalk
    group_probability: Range = _share(0.3)
    group_size: Range = _knob(2, 4)
    standing: Range = _share(0.3)               # share of pedestrians that stand still
    cyclists_per_100m: Range = _knob(0.5)      # per direction


@dataclass(frozen=True)
class Clutter:
    """Class `unknown`: street lamps, sign posts, bollards, bins, benches, advertising pillars, fences."""

    lamps_per_100m: Range = _knob(3.0)
    signs_per_100m: Range = _knob(2.0)
    objects_per_100m: Range = _knob(3.0)
    fence: Range = _share(0.1)                  # probability that an empty frontage gap is fenced


@dataclass(frozen=True)
class Lighting:
    """Sun and sky: direction, strength, ambient light, cloud cover, white balance, exposure, haze, and
    how wet the street surfaces are."""

    sun_elevation_deg: Range = _knob(25.0, 55.0)
    sun_azimuth_deg: Range = _knob(0.0, 360.0)
    sun_intensity: Range = _knob(2.2, 3.0)
    ambient: Range = _knob(0.55, 0.75)
    overcast: Range = _share(0.0, 0.3)          # 0 clear, 1 fully overcast (no cast shadows)
    red_gain: Range = _knob(0.97, 1.03)
    blue_gain: Range = _knob(0.97, 1.03)
    exposure: Range = _knob(0.9, 1.1)
    visibility: Range = _knob(600.0, 1500.0)   # metres at which haze covers 63 % of the colour
    wet_road: Range = _share(0.0)               # 0 dry … 1 wet: a darker, mirror-like street, weaker laser echoes


@dataclass(frozen=True)
class Camera:
    """Image formation: optical blur, read/shot noise, motion blur over the exposure time."""

    blur_sigma: Range = _knob(0.6)             # pixels
    noise: Range = _knob(0.012)                # std of read noise in [0,1] intensity
    motion_blur: bool = False
    exposure_time: Range = _knob(0.004)        # seconds (used when motion_blur)


@dataclass(frozen=True)
class Lidar:
    """Scanner effects: range noise (m), random dropouts, the weak-return threshold, the maximum range (m),
    the share of the 64 lasers (rings) that give no returns at all, and whether each firing is made from
    where the car is at that instant of the 0.1 s sweep (as in KITTI's raw scans)."""

    sweep_motion: bool = True
    range_noise: Range = _knob(0.02)
    dropout: Range = _share(0.02)
    weak_return: Range = _knob(0.004)
    max_range: Range = _knob(120.0)
    ring_dropout: Range = _share(0.0)


SECTIONS = {"drive": Drive, "street": Street, "buildings": Buildings, "vegetation": Vegetation,
            "traffic": Traffic, "people": People, "clutter": Clutter, "lighting": Lighting,
            "camera": Camera, "lidar": Lidar}


@dataclass(frozen=True)
class Profile:
    """A validated scene profile: one dataclass per section of the YAML file."""

    name: str
    description: str = ""
    drive: Drive = field(default_factory=Drive)
    street: Street = field(default_factory=Street)
    buildings: Buildings = field(default_factory=Buildings)
    vegetation: Vegetation = field(default_factory=Vegetation)
    traffic: Traffic = field(default_factory=Traffic)
    people: People = field(default_factory=People)
    clutter: Clutter = field(default_factory=Clutter)
    lighting: Lighting = field(default_factory=Lighting)
    camera: Camera = field(default_factory=Camera)
    lidar: Lidar = field(default_factory=Lidar)

    def digest(self, digits: int = 12) -> str:
        """A fingerprint of every knob's value, so that an edited profile (a user's file) is told apart."""
        return hashlib.sha256(repr(self).encode()).hexdigest()[:digits]


def available_profiles() -> list[str]:
    """Names of the profiles shipped with the package."""
    return sorted(path.stem for path in PROFILE_DIR.glob("*.yaml"))


def load_profile(name_or_path) -> Profile:
    """Load a shipped profile by name, or a user's profile from a YAML path."""
    if isinstance(name_or_path, Profile):
        return name_or_path
    return _build(_resolve(name_or_path), _read_merged(_resolve(name_or_path), seen=()))


def _resolve(name_or_path) -> Path:
    text = str(name_or_path)
    path = Path(text)
    if path.suffix in (".yaml", ".yml") or path.exists():
        if not path.is_file():
            raise ProfileError(f"profile file {path} does not exist")
        return path
    shipped = PROFILE_DIR / f"{text}.yaml"
    if not shipped.is_file():
        raise ProfileError(f"unknown profile {text!r}; available: {', '.join(available_profiles())}")
    return shipped


def _read_merged(path: Path, seen) -> dict:
    if path.resolve() in seen:
        raise ProfileError(f"{path}: 'extends' forms a cycle")
    try:
        data = yaml.safe_load(path.read_text()) or {}
    except yaml.YAMLError as exc:
        raise ProfileError(f"{path}: not valid YAML: {exc}") from None
    if not isinstance(data, dict):
        raise ProfileError(f"{path}: top level must be a mapping, got {type(data).__name__}")
    base = data.pop("extends", None)
    if base is None:
        return data
    parent = _resolve(base if Path(str(base)).is_absolute() or str(base) in available_profiles()
                      else path.parent / str(base))
    merged = _read_merged(parent, seen + (path.resolve(),))
    merged.pop("name", None)
    for key, value in data.items():
        if isinstance(value, dict) and isinstance(merged.get(key), dict):
            merged[key] = {**merged[key], **value}
        else:
            merged[key] = value
    return merged


def _build(path: Path, data: dict) -> Profile:
    known = {"name", "description", *SECTIONS}
    for key in data:
        if key not in known:
            raise ProfileError(f"{path}: unknown key {key!r} (known: {', '.join(sorted(known))})")
    sections = {}
    for key, cls in SECTIONS.items():
        raw = data.get(key, {}) or {}
        if not isinstance(raw, dict):
            raise ProfileError(f"{path}: {key} must be a mapping, got {raw!r}")
        sections[key] = _build_section(path, key, cls, raw)
    name = data.get("name", path.stem)
    description = data.get("description", "")
    if not isinstance(name, str) or not isinstance(description, str):
        raise ProfileError(f"{path}: name and description must be strings")
    return Profile(name=name, description=description, **sections)


def _build_section(path, section, cls, raw):
    kinds = {f.name: f for f in fields(cls)}
    values = {}
    for key, value in raw.items():
        where = f"{path}: {section}.{key}"
        if key not in kinds:
            raise ProfileError(f"{where}: unknown key (known: {', '.join(kinds)})")
        spec = kinds[key]
        default = spec.default if spec.default is not MISSING else spec.default_factory()
        values[key] = _convert(where, value, default)
        if spec.metadata.get("share") and values[key].hi > 1:
            raise ProfileError(f"{where}: is a probability or share and must lie in [0, 1], got {value!r}")
    return cls(**values)


def _convert(where, value, default):
    if isinstance(default, bool):
        if not isinstance(value, bool):
            raise ProfileError(f"{where}: must be true or false, got {value!r}")
        return value
    if isinstance(default, Range):
        pair = value if isinstance(value, list) else [value, value]
        if (len(pair) != 2 or not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in pair)):
            raise ProfileError(f"{where}: must be a number or [lo, hi], got {value!r}")
        lo, hi = float(pair[0]), float(pair[1])
        if lo > hi or lo < 0:
            raise ProfileError(f"{where}: need 0 <= lo <= hi, got {value!r}")
        return Range(lo, hi)
    if isinstance(default, int):
        if not isinstance(value, int) or isinstance(value, bool) or value < 1:
            raise ProfileError(f"{where}: must be a positive integer, got {value!r}")
        return value
    if not isinstance(value, (int, float)) or isinstance(value, bool) or value < 0:
        raise ProfileError(f"{where}: must be a number >= 0, got {value!r}")
    return float(value)
