"""Drift overlays of the simulated world: severity 0 leaves a profile as it is, severity 1 does what the overlay
claims on a rendered frame, overlays compose in the order given, and specs apply them."""
import dataclasses

import cv2
import numpy as np
import pytest

from cqp_env.core.classes import GROUND, PEDESTRIAN, VEHICLE
from cqp_env.sources import open_source
from cqp_env.sources.synthetic import SyntheticDrive, load_profile
from cqp_env.sources.synthetic.overlays import OVERLAYS, shifted
from cqp_env.sources.synthetic.sensors import beam_elevations_deg

RESOLUTION, SEED, FRAME = 2.0, 94, 5  # a coarse laser keeps each rendered frame under a second


def _frame(*shift):
    return SyntheticDrive(shifted(load_profile("urban-traffic"), shift), seed=SEED,
                          horizontal_resolution_deg=RESOLUTION).frame(FRAME)


@pytest.fixture(scope="module")
def day():
    return _frame()


def _grey(frame):
    return frame.image.mean(axis=2).astype(np.float32)


def _rings(frame):
    xyz = frame.points[:, :3]
    elevation = np.degrees(np.arctan2(xyz[:, 2], np.hypot(xyz[:, 0], xyz[:, 1])))
    return len(np.unique(np.abs(elevation[:, None] - beam_elevations_deg()[None]).argmin(axis=1)))


def _sharpness(frame):
    return np.abs(cv2.Laplacian(cv2.GaussianBlur(_grey(frame), (0, 0), 1.5), cv2.CV_32F)).mean()


def _grain(frame):
    grey = _grey(frame)
    return (grey - cv2.GaussianBlur(grey, (0, 0), 2)).std()


def _ground_echo(frame):
    return frame.points[frame.point_labels == GROUND, 3].mean()


@pytest.mark.parametrize("profile", ["urban-traffic", "pedestrian-zone", "residential", "rural", "training"])
@pytest.mark.parametrize("name", sorted(OVERLAYS))
def test_severity_zero_leaves_the_profile_unchanged(name, profile):
    base = load_profile(profile)
    assert shifted(base, [(name, 0.0)]) == base
    assert shifted(base, [(name, 1.0)]) != base


# overlay -> (measure of a rendered frame, +1 if severity 1 raises it, −1 if it lowers it)
CLAIMS = {
    "dusk": (lambda f: _grey(f).mean(), -1),
    "overcast": (lambda f: _grey(f).std(), -1),                     # no cast shadows: less contrast
    "glare": (lambda f: _grey(f).mean() - _grey(f).std(), +1),      # brighter and flatter: washed out
    "exposure": (lambda f: _grey(f).mean(), -1),
    "white_balance": (lambda f: f.image[..., 2].mean() / f.image[..., 0].mean(), +1),  # blue over red
    "noise": (_grain, +1),
    "motion_blur": (_sharpness, -1),
    "fog": (lambda f: _grey(f).std(), -1),
    "wet_road": (_ground_echo, -1),                                 # weaker laser echoes from the street
    "ring_dropout": (_rings, -1),
    "short_range": (lambda f: np.linalg.norm(f.points[:, :3], axis=1).max(), -1),
    "class_mix": (lambda f: np.mean(f.labels == PEDESTRIAN) - np.mean(f.labels == VEHICLE), +1),
}


@pytest.mark.parametrize("name", sorted(OVERLAYS))
def test_severity_one_does_what_the_overlay_claims(day, name):
    measure, sign = CLAIMS[name]
    shifted_frame = _frame((name, 1.0))
    assert sign * (measure(shifted_frame) - measure(day)) > 0, name


def test_laser_overlays_change_the_scan_as_documented(day):
    dropped, short = _frame(("ring_dropout", 1.0)), _frame(("short_range", 1.0))
    assert _rings(day) == 64 and _rings(dropped) == 32 and len(dropped.points) < 0.6 * len(day.points)
    assert np.linalg.norm(short.points[:, :3], axis=1).max() <= 30.0 + 1.0  # range noise and crown depth
    assert np.array_equal(dropped.image, day.image)  # the camera does not see the laser's faults


def test_dusk_ladder_darkens_with_severity(day):
    brightness = [_grey(frame).mean() for frame in (day, *(_frame(("dusk", s)) for s in (0.25, 0.5, 1.0)))]
    assert brightness == sorted(brightness, reverse=True)


def test_overlays_compose_in_the_order_given():
    base = load_profile("pedestrian-zone")
    both = shifted(base, [("dusk", 0.6), ("fog", 0.3)])
    assert both == shifted(shifted(base, [("dusk", 0.6)]), [("fog", 0.3)])
    # dusk clears the sky, fog clouds it: whichever comes last sets the cloud cover
    assert both.lighting.overcast != shifted(base, [("fog", 0.3), ("dusk", 0.6)]).lighting.overcast
    assert shifted(base, [("exposure", 1.0), ("exposure", 1.0)]).lighting.exposure.lo == pytest.approx(
        base.lighting.exposure.lo * 0.3 ** 2)


def test_a_spec_applies_its_shift_and_names_it_in_the_identity():
    plain = open_source("synthetic:pedestrian-zone?frames=2")
    source = open_source("synthetic:pedestrian-zone?frames=2&shift=dusk:0.6,fog:0.3")
    assert source.drive.profile == shifted(plain.drive.profile, [("dusk", 0.6), ("fog", 0.3)])
    assert source.identity.startswith("synthetic:pedestrian-zone?frames=2&seed=0&resolution=0.17"
                                      "&shift=dusk:0.6,fog:0.3#profile=")
    assert source.identity.split("#")[1] != plain.identity.split("#")[1]


def test_overlays_keep_profiles_valid():
    for name in OVERLAYS:
        profile = shifted(load_profile("training"), [(name, 1.0)])
        for section in ("lighting", "camera", "lidar", "people", "traffic"):
            for knob in dataclasses.fields(getattr(profile, section)):
                value = getattr(getattr(profile, section), knob.name)
                if hasattr(value, "lo"):
                    assert 0 <= value.lo <= value.hi and (not knob.metadata.get("share") or value.hi <= 1), (name, knob)
