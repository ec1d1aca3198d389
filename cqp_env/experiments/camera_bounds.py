"""The simulated camera and light beside real KITTI's (docs/results/camera_bounds.md), by the same code on both, so
that the world's camera stays within what KITTI's shows and is no perception knob in disguise. Per image, grey and
at full resolution: noise by Immerkær's estimator (1996: the mean absolute response to the 3×3 mask that cancels
linear and quadratic structure, × √(π/2)/6) over the flat unsaturated half (Sobel gradient below its median), in
grey levels, an upper bound on the sensor noise since texture left there reads as noise; blur by
skimage.measure.blur_effect (Crété-Roffet et al. 2007; 0 sharp … 1 blurred); the light from the label images:
highlights (a channel at 250 or more), shadows (grey at 25 or less), mean HSV saturation, and each class's grey
spread and mean (the sun-to-shadow contrast inside a class, the contrast between classes)."""
from __future__ import annotations

import cv2
import numpy as np
from skimage.measure import blur_effect

from cqp_env.core.classes import BUILDING, GROUND, SKY, VEGETATION
from cqp_env.core.metrics import student_interval
from cqp_env.experiments.study import REPO
from cqp_env.scenarios import WORLD_RANGES
from cqp_env.sources.kitti import LabelledImages
# cqp_env.sources.synthetic is imported inside run(): it loads open3d, the simulated world's ray casting

SUMMARY = "noise, blur and light of real KITTI training images beside simulated profiles', by the same code"
PAGE = "docs/results/camera_bounds.md"
REAL = REPO.parent / "shared" / "data" / "kitti_unizg" / "train"  # training frames: the only real ones to set a knob on
IMMERKAER = np.array([[1, -2, 1], [-2, 4, -2], [1, -2, 1]], np.float64)
LIGHT_CLASSES = {"ground": GROUND, "vegetation": VEGETATION, "building": BUILDING, "sky": SKY}
MIN_CLASS_PIXELS = 500  # a class with fewer pixels in an image gives no spread or mean for it
PARAMETERS = {
    "full": {"profiles": ["drive-0093", "drive-0059", "drive-0071", "drive-0038", "drive-0048"],
             "worlds": "calibration", "world_offsets": [0], "frames": [0, 10]},
    "quick": {"profiles": ["drive-0093"], "worlds": "calibration", "world_offsets": [0], "frames": [0]},
}


def run(parameters: dict, workdir=None) -> dict:
    """{"parameters", "rows": [{"images": what was measured, "measures": one dict per image}]}: the real training
    images first, then each profile over its worlds and frames (in memory: nothing goes to `workdir`)."""
    from cqp_env.sources.synthetic import SyntheticDrive

    p = parameters
    worlds = [WORLD_RANGES[p["worlds"]] + offset for offset in p["world_offsets"]]
    rows = [{"images": "real kitti_unizg/train", "measures": [measures(f.image, f.labels) for f in LabelledImages(REAL)]}]
    for profile in p["profiles"]:
        frames = [SyntheticDrive(profile, seed=world).frame(i) for world in worlds for i in p["frames"]]
        rows.append({"images": f"simulated {profile}, worlds {worlds}, frames {p['frames']}",
                     "measures": [measures(frame.image, frame.labels) for frame in frames]})
    return {"parameters": parameters, "rows": rows}


def flat_noise(grey) -> float:
    """Immerkær's noise σ of a grey image (its units) over its flat unsaturated half (grey 6–249)."""
    response = np.abs(cv2.filter2D(grey, -1, IMMERKAER, borderType=cv2.BORDER_REFLECT))[1:-1, 1:-1]
    gradient = np.hypot(cv2.Sobel(grey, -1, 1, 0), cv2.Sobel(grey, -1, 0, 1))[1:-1, 1:-1]
    inner = grey[1:-1, 1:-1]
    unclipped = (inner > 5) & (inner < 250)  # a saturated sky has no noise to see
    flat = unclipped & (gradient <= np.median(gradient[unclipped]))
    return float(np.sqrt(np.pi / 2) / 6 * response[flat].mean())


def measures(image_rgb, labels) -> dict:
    """Noise, blur and light of one uint8 RGB image with its class-id labels (a class too small in the image gives
    None, left out of the summaries)."""
    image = np.ascontiguousarray(image_rgb)
    grey = cv2.cvtColor(image, cv2.COLOR_RGB2GRAY).astype(np.float64)
    found = {"noise": flat_noise(grey), "blur": float(blur_effect(grey / 255.0)),
             "highlights": float((image.max(axis=2) >= 250).mean()), "shadows": float((grey <= 25).mean()),
             "saturation": float(cv2.cvtColor(image, cv2.COLOR_RGB2HSV)[:, :, 1].mean() / 255)}
    for name, cls in LIGHT_CLASSES.items():
        inside = grey[labels == cls]
        enough = inside.size >= MIN_CLASS_PIXELS
        if name != "sky":
            found[f"spread {name}"] = float(inside.std()) if enough else None
        found[f"grey {name}"] = float(inside.mean()) if enough else None
    return found


def summary(values) -> str:
    """Mean ± 95 % CI (t) over the values given, with n, min and max."""
    values = np.array([v for v in values if v is not None], float)
    mean, half = student_interval(values)
    return f"{mean:.3f} ± {half:.3f} (n={len(values)}, {values.min():.3f}–{values.max():.3f})"


def blocks(data: dict) -> dict:
    """The camera table (noise, blur) and the light table, one row per set of images."""
    rows = data["rows"]
    columns = list(rows[0]["measures"][0])
    out = {}
    for block, names in (("camera", columns[:2]), ("light", columns[2:])):
        lines = ["| images | " + " | ".join(names) + " |", "|---|" + "---|" * len(names)]
        lines += [f"| {row['images']} | " + " | ".join(summary([m[c] for m in row["measures"]]) for c in names) + " |"
                  for row in rows]
        out[block] = "\n".join(lines)
    return out
