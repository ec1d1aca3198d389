"""Drift overlays: the conditions a perception stack meets (lighting, camera, weather, laser, class mix),
each a function `overlay(profile, severity) -> Profile` with severity in [0, 1]: 0 leaves the profile as it
is, 1 is the strongest. A source spec applies them in order: `synthetic:pedestrian-zone?shift=dusk:0.6,fog:0.3`.

Each knob moves from the base profile's value linearly in the severity, towards a target range or to a
multiple of itself (visibility moves geometrically, so that fog thickens evenly over the ladder).

>>> from cqp_env.sources.synthetic import load_profile
>>> shifted(load_profile("urban-traffic"), [("dusk", 1.0)]).lighting.sun_elevation_deg
Range(lo=2.0, hi=6.0)
"""
from __future__ import annotations

from dataclasses import replace

from .profile import Profile, Range


def _toward(lo: float, hi: float):
    """Move a knob's range [a, b] to [a + s·(lo − a), b + s·(hi − b)]."""
    return lambda knob, s: Range(knob.lo + s * (lo - knob.lo), knob.hi + s * (hi - knob.hi))


def _times(factor: float):
    """Scale a knob by 1 + s·(factor − 1)."""
    return lambda knob, s: Range(knob.lo * (1 + s * (factor - 1)), knob.hi * (1 + s * (factor - 1)))


def _plus(amount: float):
    """Add s·amount to a knob."""
    return lambda knob, s: Range(knob.lo + s * amount, knob.hi + s * amount)


def _geometric(lo: float, hi: float):
    """Move a knob's range [a, b] to [a^(1−s)·lo^s, b^(1−s)·hi^s]."""
    return lambda knob, s: Range(knob.lo ** (1 - s) * lo ** s, knob.hi ** (1 - s) * hi ** s)


def _switched_on(flag: bool, s: float) -> bool:
    return flag or s > 0


def _moved(profile: Profile, severity: float, moves: dict) -> Profile:
    """The profile with the knobs of `moves` ({section: {knob: move}}) moved by the severity."""
    sections = {}
    for section, knobs in moves.items():
        values = getattr(profile, section)
        moved = {knob: move(getattr(values, knob), severity) for knob, move in knobs.items()}
        sections[section] = replace(values, **moved)
    return replace(profile, **sections)


def dusk(profile: Profile, severity: float) -> Profile:
    """Low sun, warm and dim light, long shadows: at 1 the sun 2–6° high, sun and sky light ×0.35, no
    clouds, white balance red ×1.12 and blue ×0.85."""
    return _moved(profile, severity, {"lighting": {
        "sun_elevation_deg": _toward(2, 6), "sun_intensity": _times(0.35), "ambient": _times(0.35),
        "overcast": _toward(0, 0), "red_gain": _times(1.12), "blue_gain": _times(0.85)}})


def overcast(profile: Profile, severity: float) -> Profile:
    """Cloud cover: at 1 a fully overcast grey sky, diffuse light and no cast shadows."""
    return _moved(profile, severity, {"lighting": {"overcast": _toward(1, 1)}})


def glare(profile: Profile, severity: float) -> Profile:
    """Sun low in front, washed-out image: at 1 the sun 3–8° high within 10° of the driving direction, no
    clouds, exposure ×1.6 and visibility ×0.3 (a bright veil over the distance)."""
    return _moved(profile, severity, {"lighting": {
        "sun_elevation_deg": _toward(3, 8), "sun_azimuth_deg": _toward(350, 370), "overcast": _toward(0, 0),
        "exposure": _times(1.6), "visibility": _times(0.3)}})


def exposure(profile: Profile, severity: float) -> Profile:
    """Under-exposure: at 1 the exposure ×0.3."""
    return _moved(profile, severity, {"lighting": {"exposure": _times(0.3)}})


def white_balance(profile: Profile, severity: float) -> Profile:
    """A blue colour cast (a camera balanced for warmer light): at 1 red gain ×0.75, blue gain ×1.3."""
    return _moved(profile, severity, {"lighting": {"red_gain": _times(0.75), "blue_gain": _times(1.3)}})


def noise(profile: Profile, severity: float) -> Profile:
    """Sensor noise: at 1 the read noise raised by 0.06 (of full scale; shot noise grows with it)."""
    return _moved(profile, severity, {"camera": {"noise": _plus(0.06)}})


def motion_blur(profile: Profile, severity: float) -> Profile:
    """Motion blur of the ego motion, on at any severity > 0: at 1 a 30 ms exposure."""
    return _moved(profile, severity, {"camera": {"motion_blur": _switched_on, "exposure_time": _toward(0.03, 0.03)}})


def fog(profile: Profile, severity: float) -> Profile:
    """Fog: at 1 visibility 30–50 m and a grey sky (overcast 0.7–0.9)."""
    return _moved(profile, severity, {"lighting": {"visibility": _geometric(30, 50), "overcast": _toward(0.7, 0.9)}})


def wet_road(profile: Profile, severity: float) -> Profile:
    """A wet street: at 1 road, kerbs, sidewalks and plazas 60 % darker, glossy (they mirror the sky) and
    echoing half the laser light back (more weak returns lost)."""
    return _moved(profile, severity, {"lighting": {"wet_road": _toward(1, 1)}})


def ring_dropout(profile: Profile, severity: float) -> Profile:
    """Whole lasers missing: at 1 half of the 64 rings (drawn per drive) give no returns, so laser segments
    thin out and constraint groups change."""
    return _moved(profile, severity, {"lidar": {"ring_dropout": _toward(0.5, 0.5)}})


def short_range(profile: Profile, severity: float) -> Profile:
    """A shorter-ranged scanner: at 1 no returns beyond 30 m (120 m by default)."""
    return _moved(profile, severity, {"lidar": {"max_range": _toward(30, 30)}})


def class_mix(profile: Profile, severity: float) -> Profile:
    """More people, fewer vehicles: at 1 pedestrians and cyclists ×4, parked and moving vehicles ×0.2."""
    return _moved(profile, severity, {
        "people": {"pedestrians_per_100m": _times(4), "cyclists_per_100m": _times(4)},
        "traffic": {"parked_per_100m": _times(0.2), "moving_per_100m": _times(0.2), "ego_lane_per_100m": _times(0.2)}})


OVERLAYS = {overlay.__name__: overlay for overlay in (dusk, overcast, glare, exposure, white_balance, noise,
                                                      motion_blur, fog, wet_road, ring_dropout, short_range, class_mix)}


def shifted(profile: Profile, shift) -> Profile:
    """The profile with the overlays of `shift` ((name, severity) pairs) applied in order."""
    for name, severity in shift:
        profile = OVERLAYS[name](profile, severity)
    return profile
