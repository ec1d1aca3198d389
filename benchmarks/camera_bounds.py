"""Camera noise and blur of real KITTI images beside the simulated camera's, so that the world's camera model stays
within what KITTI's camera shows (it must not become a perception knob in disguise).

Two no-reference measures, the same code on real and simulated images (grey, full resolution):
- noise: Immerkær's estimator (1996: the mean absolute response to the 3×3 mask that cancels linear and
  quadratic image structure, times √(π/2)/6) on the flat half of the image (unsaturated pixels whose Sobel gradient
  is below their median), in grey levels of 255; texture left in the flat half reads as noise, so it bounds the sensor noise
  from above;
- blur: skimage.measure.blur_effect (Crété-Roffet et al. 2007: how much a further blur changes the image's
  gradients; 0 sharp … 1 blurred).
Every figure is a mean ± Student-t 95 % interval over images, with min and max.

    .venv/bin/python benchmarks/camera_bounds.py --real ../shared/data/kitti_unizg/train/image \\
        --synthetic drive-0093 drive-0059 drive-0071 drive-0038 --seeds 2000 --frames 0 10
"""
from __future__ import annotations

import argparse
from pathlib import Path

import cv2
import numpy as np
from scipy import stats
from skimage.measure import blur_effect
from tqdm import tqdm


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


def summary(values) -> str:
    values = np.asarray(values, float)
    n = len(values)
    half = stats.t.ppf(0.975, n - 1) * values.std(ddof=1) / np.sqrt(n) if n > 1 else float("nan")
    return f"{values.mean():.3f} ± {half:.3f} (n={n}, {values.min():.3f}–{values.max():.3f})"


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--real", nargs="*", default=[], help="folders of real KITTI PNG images")
    parser.add_argument("--synthetic", nargs="*", default=[], help="profiles of the simulated world")
    parser.add_argument("--seeds", type=int, nargs="+", default=[2000])
    parser.add_argument("--frames", type=int, nargs="+", default=[0, 10])
    args = parser.parse_args()
    rows = []
    for folder in args.real:
        paths = sorted(Path(folder).glob("*.png"))
        if not paths:
            parser.error(f"--real {folder}: no PNG images")
        found = [camera_measures(cv2.imread(str(p))[:, :, ::-1]) for p in tqdm(paths, desc=Path(folder).name)]
        rows.append((f"real {folder}", found))
    if args.synthetic:
        from cqp_env.sources.synthetic import SyntheticDrive  # noqa: PLC0415
        for profile in args.synthetic:
            found = []
            for seed in args.seeds:
                drive = SyntheticDrive(profile, seed=seed)
                found += [camera_measures(drive.frame(i).image) for i in tqdm(args.frames, desc=f"{profile}/{seed}")]
            rows.append((f"synthetic {profile}, worlds {args.seeds}, frames {args.frames}", found))
    print("| images | noise (grey levels) | blur effect |\n|---|---|---|")
    for name, found in rows:
        print(f"| {name} | {summary([f['noise'] for f in found])} | {summary([f['blur'] for f in found])} |")


if __name__ == "__main__":
    main()
