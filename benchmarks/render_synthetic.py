"""Render example frames of the simulated world to PNG: image, label overlay, and the scan projected
into the image coloured by range, for looking at what the generator makes (a viewer: the profiles' class shares
are experiment profile-shares).

    .venv/bin/python benchmarks/render_synthetic.py --out out/synthetic-examples --frames 0 40
"""
from __future__ import annotations

import argparse
from pathlib import Path

import cv2
import numpy as np

from cqp_env.core.classes import CLASS_COLOURS, N_CLASSES
from cqp_env.sources.synthetic import SyntheticDrive, available_profiles


def label_overlay(image, labels):
    colours = CLASS_COLOURS[np.minimum(labels, N_CLASSES - 1)]
    return (0.45 * image + 0.55 * colours).astype(np.uint8)


def lidar_overlay(frame):
    canvas = (frame.image * 0.5).astype(np.uint8)
    uv, depth = frame.calib.velo_to_image(frame.points[:, :3].astype(np.float64))
    h, w = frame.image.shape[:2]
    ok = (depth > 0.5) & (uv[:, 0] >= 0) & (uv[:, 0] < w) & (uv[:, 1] >= 0) & (uv[:, 1] < h)
    u, v = uv[ok, 0].astype(int), uv[ok, 1].astype(int)
    hue = np.clip(depth[ok] / 50.0 * 150, 0, 150).astype(np.uint8)
    hsv = np.stack([hue, np.full_like(hue, 255), np.full_like(hue, 255)], axis=1)[None]
    rgb = cv2.cvtColor(hsv, cv2.COLOR_HSV2RGB)[0]
    canvas[v, u] = rgb
    return canvas


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", type=Path, default=Path("out/synthetic-examples"))
    parser.add_argument("--profiles", nargs="+", default=available_profiles())
    parser.add_argument("--frames", nargs="+", type=int, default=[0])
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--resolution", type=float, default=0.17, help="lidar horizontal resolution (deg)")
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    for name in args.profiles:
        drive = SyntheticDrive(name, seed=args.seed, horizontal_resolution_deg=args.resolution)
        for index in args.frames:
            frame = drive.frame(index)
            panel = np.vstack([frame.image, label_overlay(frame.image, frame.labels), lidar_overlay(frame)])
            path = args.out / f"{name}_{args.seed}_{index:04d}.png"
            cv2.imwrite(str(path), panel[:, :, ::-1])
            print(path, len(frame.points), "points")


if __name__ == "__main__":
    main()
