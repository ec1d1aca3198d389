"""Camera noise and blur of real KITTI images beside the simulated camera's, so that the world's camera model stays
within what KITTI's camera shows (it must not become a perception knob in disguise).

Two no-reference measures, the same code on real and simulated images (grey, full resolution):
- noise: Immerkær's estimator (1996: the mean absolute response to the 3×3 mask that cancels linear and
  quadratic image structure, times √(π/2)/6) on the flat half of the image (unsaturated pixels whose Sobel gradient
  is below their median), in grey levels of 255; texture left in the flat half reads as noise, so it bounds the sensor noise
  from above;
- blur: skimage.measure.blur_effect (Crété-Roffet et al. 2007: how much a further blur changes the image's
  gradients; 0 sharp … 1 blurred).
With `--light`, the light as the camera recorded it, from the label images as well (real: a labelled-image folder
`image/` + `label/`; simulated: the frames' own labels):
- highlights: share of pixels with a channel at 250 or more (sunlit facades and sky clipping);
- shadows: share of pixels with grey at 25 or less (cast shadows the exposure leaves near black);
- saturation: mean HSV saturation (0–1);
- spread in ground / vegetation / building: the standard deviation of grey (0–255) inside each class, per image:
  the sun-to-shadow contrast a superpixel classifier meets inside one class;
- grey of ground / vegetation / building / sky: each class's mean grey, the contrast between classes.
Every figure is the mean ± 95 % CI (t) over images, with n, min and max.

    .venv/bin/python benchmarks/camera_bounds.py --real ../shared/data/kitti_unizg/train/image \\
        --synthetic drive-0093 drive-0059 drive-0071 drive-0038 --seeds 2000 --frames 0 10
    .venv/bin/python benchmarks/camera_bounds.py --light --real ../shared/data/kitti_unizg/train \
        --synthetic drive-0093 drive-0059 drive-0071 drive-0038 --seeds 2000 --frames 0 10
"""
from __future__ import annotations

import argparse
from pathlib import Path

import cv2
import numpy as np
from skimage.measure import blur_effect
from tqdm import tqdm

from cqp_env.core.classes import BUILDING, GROUND, SKY, VEGETATION
from cqp_env.core.metrics import student_interval
from cqp_env.sources.kitti import LabelledImages
from cqp_env.sources.synthetic import SyntheticDrive


IMMERKAER = np.array([[1, -2, 1], [-2, 4, -2], [1, -2, 1]], np.float64)


def flat_noise(grey) -> float:
    """Immerkær's noise sigma of a grey image (same units), over its flat unsaturated half (Sobel gradient below the median; grey 6–249)."""
    response = np.abs(cv2.filter2D(grey, -1, IMMERKAER, borderType=cv2.BORDER_REFLECT))[1:-1, 1:-1]
    gradient = np.hypot(cv2.Sobel(grey, -1, 1, 0), cv2.Sobel(grey, -1, 0, 1))[1:-1, 1:-1]
    inner = grey[1:-1, 1:-1]
    unclipped = (inner > 5) & (inner < 250)  # a saturated sky has no noise to see
    flat = unclipped & (gradient <= np.median(gradient[unclipped]))
    return float(np.sqrt(np.pi / 2) / 6 * response[flat].mean())


def camera_measures(image_rgb) -> dict:
    """Noise (grey levels) and blur effect of one uint8 RGB image."""
    grey = cv2.cvtColor(np.ascontiguousarray(image_rgb), cv2.COLOR_RGB2GRAY).astype(np.float64)
    return {"noise": flat_noise(grey), "blur": float(blur_effect(grey / 255.0))}


LIGHT_CLASSES = {"ground": GROUND, "vegetation": VEGETATION, "building": BUILDING, "sky": SKY}


def light_measures(image_rgb, labels) -> dict:
    """Highlights, shadows, saturation, and per-class grey spread and mean of one uint8 RGB image with its
    class-id labels (a class absent from the image gives NaN, left out of the summaries)."""
    image = np.ascontiguousarray(image_rgb)
    grey = cv2.cvtColor(image, cv2.COLOR_RGB2GRAY).astype(np.float64)
    found = {"highlights": float((image.max(axis=2) >= 250).mean()), "shadows": float((grey <= 25).mean()),
             "saturation": float(cv2.cvtColor(image, cv2.COLOR_RGB2HSV)[:, :, 1].mean() / 255)}
    for name, cls in LIGHT_CLASSES.items():
        inside = grey[labels == cls]
        enough = inside.size >= 500
        if name != "sky":
            found[f"spread {name}"] = float(inside.std()) if enough else float("nan")
        found[f"grey {name}"] = float(inside.mean()) if enough else float("nan")
    return found


def summary(values) -> str:
    """Mean ± 95 % CI (t) over the finite values, with n, min and max."""
    values = np.asarray(values, float)
    values = values[np.isfinite(values)]
    mean, half = student_interval(values)
    return f"{mean:.3f} ± {half:.3f} (n={len(values)}, {values.min():.3f}–{values.max():.3f})"


def measures(image, labels, light: bool) -> dict:
    """The camera's measures of one image, and its light's when asked for."""
    return {**camera_measures(image), **(light_measures(image, labels) if light else {})}


def real_images(folder, light: bool):
    """(image, labels) of a folder of PNGs, or of a labelled-image folder (image/ + label/) for the light."""
    if light:
        return ((f.image, f.labels) for f in LabelledImages(folder))
    return ((cv2.imread(str(p))[:, :, ::-1], None) for p in sorted(Path(folder).glob("*.png")))


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--real", nargs="*", default=[], help="folders of real KITTI PNG images (with --light: "
                        "labelled-image folders holding image/ and label/)")
    parser.add_argument("--synthetic", nargs="*", default=[], help="profiles of the simulated world")
    parser.add_argument("--seeds", type=int, nargs="+", default=[2000], help="world seeds of the simulated drives")
    parser.add_argument("--frames", type=int, nargs="+", default=[0, 10], help="frame indices of each simulated drive")
    parser.add_argument("--light", action="store_true", help="also measure the light (needs label images)")
    args = parser.parse_args()
    rows = []
    for folder in args.real:
        found = [measures(image, labels, args.light) for image, labels in tqdm(real_images(folder, args.light),
                                                                             desc=Path(folder).name)]
        if not found:
            parser.error(f"--real {folder}: no PNG images")
        rows.append((f"real {folder}", found))
    for profile in args.synthetic:
        found = []
        for seed in args.seeds:
            drive = SyntheticDrive(profile, seed=seed)
            for i in tqdm(args.frames, desc=f"{profile}/{seed}"):
                frame = drive.frame(i)
                found.append(measures(frame.image, frame.labels, args.light))
        rows.append((f"synthetic {profile}, worlds {args.seeds}, frames {args.frames}", found))
    columns = list(rows[0][1][0]) if rows else []
    print("| images | " + " | ".join(columns) + " |\n|---|" + "---|" * len(columns))
    for name, found in rows:
        print(f"| {name} | " + " | ".join(summary([f[c] for f in found]) for c in columns) + " |")


if __name__ == "__main__":
    main()
