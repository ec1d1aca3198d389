"""Light and image formation: sun and sky light with cast shadows, sky, haze, white balance, exposure,
tone curve, optical and motion blur, and sensor noise."""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import cv2
import numpy as np

from .irradiance import diffuse_light, hazed
from .meshes import dot3, rotate
from .profile import Profile
from .sensors import camera_rays
from .reflection import sky_reflection
from .rng import generator
from .sensor_response import sensor_response
from .textures import noise


SKY_BRIGHTNESS = 2.7  # sky radiance relative to a white sunlit surface's ambient share: cameras exposed for
                      # the street see the sky saturated, as in KITTI's images (0.91 of real sky pixels clip)
# The light as KITTI's camera records it (`cqp-env experiment camera-bounds`, docs/results world calibration K4):
# sunlit surfaces clip and cast shadows fall near black, so direct sun is strong against the light of a clear sky;
# cloud cover turns the sun's light into sky light, up to the old diffuse level under a full overcast.
SUN_GAIN = 2.5            # the profiles' sun intensity, times this
CLEAR_SKY_LIGHT = 0.3     # the profiles' ambient (sky) light under a clear sky, times this
OVERCAST_SKY_LIGHT = 1.5  # ... and under a full overcast


@dataclass(frozen=True)
class Light:
    """The drive's lighting, drawn from the profile: sun direction (unit, towards the sun) and colours."""

    sun_direction: np.ndarray
    sun_rgb: np.ndarray
    ambient_rgb: np.ndarray
    zenith_rgb: np.ndarray
    horizon_rgb: np.ndarray
    overcast: float
    gains: np.ndarray
    exposure: float
    visibility: float
    wetness: float        # of the street surfaces, 0 dry … 1 wet


@dataclass(frozen=True)
class CameraModel:
    """Image-formation settings of the drive."""

    blur_sigma: float
    noise: float
    motion_blur: bool
    exposure_time: float


def lighting(profile: Profile, seed: int) -> Light:
    """Draw the drive's sun, sky, white balance, exposure, haze and road wetness."""
    rng = generator(seed, "light")
    lp = profile.lighting
    elevation = np.radians(lp.sun_elevation_deg.draw(rng))
    azimuth = np.radians(lp.sun_azimuth_deg.draw(rng))
    overcast = min(1.0, lp.overcast.draw(rng))
    sun_dir = np.array([np.cos(elevation) * np.cos(azimuth), np.cos(elevation) * np.sin(azimuth), np.sin(elevation)])
    low_sun = np.exp(-elevation / np.radians(12))              # low sun: warmer light
    sun_rgb = SUN_GAIN * lp.sun_intensity.draw(rng) * (1 - 0.85 * overcast) * np.array([1.0, 0.95 - 0.1 * low_sun, 0.88 - 0.3 * low_sun])
    clear_zenith, grey = np.array([0.22, 0.40, 0.85]), np.array([0.72, 0.74, 0.78])
    zenith = (1 - overcast) * clear_zenith + overcast * grey
    clear_horizon = (1 - low_sun) * np.array([0.72, 0.80, 0.92]) + low_sun * np.array([0.95, 0.80, 0.62])
    horizon = (1 - overcast) * clear_horizon + overcast * grey * 1.05
    sky_light = CLEAR_SKY_LIGHT + (OVERCAST_SKY_LIGHT - CLEAR_SKY_LIGHT) * overcast
    ambient = lp.ambient.draw(rng) * (0.7 * zenith + 0.3 * horizon) / 0.6 * sky_light
    f32 = np.float32
    return Light(sun_dir.astype(f32), sun_rgb.astype(f32), ambient.astype(f32), zenith.astype(f32),
                 horizon.astype(f32), overcast, np.array([lp.red_gain.draw(rng), 1.0, lp.blue_gain.draw(rng)], f32),
                 lp.exposure.draw(rng), lp.visibility.draw(rng), min(1.0, lp.wet_road.draw(rng)))


def camera_model(profile: Profile, seed: int) -> CameraModel:
    rng = generator(seed, "light", 1)
    c = profile.camera
    return CameraModel(c.blur_sigma.draw(rng), c.noise.draw(rng), c.motion_blur, c.exposure_time.draw(rng))


def sky(directions, light: Light, ego_xy):
    """Radiance (N×3) of rays that hit nothing: zenith-horizon gradient, sun glow, and clouds."""
    up = np.clip(directions[:, 2], 0.0, 1.0)
    a = np.sqrt(up)[:, None]
    colour = light.horizon_rgb * (1 - a) + light.zenith_rgb * a
    glow = np.clip(dot3(directions, light.sun_direction), -1, 1)
    colour = colour + (1 - light.overcast) * np.exp((glow - 1) * 30)[:, None] * light.sun_rgb * 0.15
    height = 1500.0 / np.maximum(directions[:, 2], 0.03)
    cx, cy = ego_xy[0] + directions[:, 0] * height, ego_xy[1] + directions[:, 1] * height
    cloud = noise(cx, cy, 90.0) * 0.6 + noise(cx + 3e3, cy, 25.0) * 0.4
    cover = np.clip((cloud - (0.75 - 0.55 * light.overcast)) * 4, 0, 1) * np.clip(up * 8, 0, 1)
    colour = colour * (1 - cover[:, None]) + (0.85 * light.horizon_rgb + 0.15)[None, :] * cover[:, None] * 1.1
    return colour * SKY_BRIGHTNESS


def radiance(albedo, normal, view, sun, sky_light, gloss, light: Light):
    """Radiance (N×3) of surface hits: diffuse sun (times its visibility `sun`), sky light from the upper
    hemisphere (times `sky_light`) and light reflected by the ground from the lower one, plus a sky
    reflection on glossy surfaces weighted by Schlick's Fresnel term."""
    colour = diffuse_light(albedo, normal, sun, sky_light, light.sun_direction, light.sun_rgb, light.ambient_rgb,
                           ground_bounce(light))
    return sky_reflection(colour, normal, view, gloss, light.horizon_rgb * 0.5 + light.zenith_rgb * 0.5,
                          light.horizon_rgb * 0.25)


GROUND_ALBEDO = 0.2  # street surfaces (asphalt, paving): what they reflect lights what faces downwards


def ground_bounce(light: Light) -> np.ndarray:
    """Irradiance (RGB) on a downward-facing surface from the ground below it, lit by the sun and the sky."""
    return GROUND_ALBEDO * (max(float(light.sun_direction[2]), 0.0) * light.sun_rgb + light.ambient_rgb)


def haze(colour, distance, light: Light):
    """Blend towards the horizon colour with distance (Koschmieder's law); works in place on `colour`."""
    return hazed(colour, np.exp(distance * np.float32(-1.0 / light.visibility)), light.horizon_rgb)


def motion_blur(linear, depth, pose_now, pose_open, calibration, samples=5):
    """Average the image over the exposure: each pixel's scene point is re-projected into the camera at
    shutter opening (ego motion only) and the image is sampled along the way (cv2.remap)."""
    h, w, _ = linear.shape
    origin, directions = camera_rays()
    d = np.where(np.isfinite(depth), depth, 1e4).reshape(-1, 1)
    points_now = origin + directions * d                      # Velodyne frame at `pose_now`
    to_open = np.linalg.inv(pose_open) @ pose_now
    points_open = rotate(points_now, to_open[:3, :3]) + to_open[:3, 3].astype(np.float32)
    uv_open, _ = calibration.velo_to_image(points_open)
    grid_u, grid_v = np.meshgrid(np.arange(w, dtype=np.float32), np.arange(h, dtype=np.float32))
    du = uv_open[:, 0].reshape(h, w).astype(np.float32) - grid_u
    dv = uv_open[:, 1].reshape(h, w).astype(np.float32) - grid_v
    total = np.zeros_like(linear)
    for s in np.linspace(0.0, 1.0, samples, dtype=np.float32):
        total += cv2.remap(linear, grid_u + s * du, grid_v + s * dv, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
    return total / samples


def develop(linear, light: Light, camera: CameraModel, rng) -> np.ndarray:
    """Linear radiance H×W×3 → uint8 image: optical blur, white balance, exposure and vignetting, tone
    curve, read and shot noise, quantisation."""
    h, w, _ = linear.shape
    image = cv2.GaussianBlur(linear, (0, 0), camera.blur_sigma) if camera.blur_sigma > 0 else linear
    gain = _exposure_map(h, w, *(light.gains * light.exposure * EXPOSURE_SCALE).tolist())
    # tone curve: linear up to the white point, where the sensor clips, then display gamma; through a lookup table
    tone = _tone_table()
    # read noise plus shot noise growing with the signal
    sigma = np.sqrt(np.float32(camera.noise ** 2) + np.float32((camera.noise * 1.5) ** 2) * tone)
    return sensor_response(image, gain, tone, sigma, _noise_window(rng, h, w), np.float32(TONE_STEPS / TONE_MAX))


def _noise_window(rng, h, w):
    """Unit Gaussian sensor noise for one image: a window at a random offset into a fixed field twice the
    image size (drawing 1.4 M fresh normals per frame costs more than the rest of the camera pipeline)."""
    field = _noise_field(h, w)
    dy, dx = rng.integers(0, h), rng.integers(0, w)
    return field[dy:dy + h, dx:dx + w]


@lru_cache(maxsize=1)
def _noise_field(h, w):
    return np.random.default_rng(375).standard_normal((2 * h, 2 * w, 3), dtype=np.float32)


TONE_STEPS, TONE_MAX = 4096, 4.0  # the lookup table's steps over exposure-scaled radiance 0 … TONE_MAX
TONE_GAMMA = 1.3      # display gamma of the tone curve, which clips at exposure-scaled radiance 1 (white)
EXPOSURE_SCALE = 0.72  # exposure 1 maps a sunlit mid-grey wall to about KITTI's typical brightness


@lru_cache(maxsize=1)
def _tone_table():
    x = (np.arange(TONE_STEPS, dtype=np.float64) + 0.5) * TONE_MAX / TONE_STEPS
    return (np.minimum(x, 1.0) ** (1 / TONE_GAMMA)).astype(np.float32)


@lru_cache(maxsize=4)
def _exposure_map(h, w, red, green, blue):
    """Per-pixel, per-channel gain: white balance and exposure times a mild vignetting."""
    yy, xx = np.mgrid[0:h, 0:w].astype(np.float32)
    vignette = 1 - 0.25 * (((xx - w / 2) / (w / 2)) ** 2 + ((yy - h / 2) / (w / 2)) ** 2)
    return vignette[:, :, None] * np.array([red, green, blue], np.float32)
