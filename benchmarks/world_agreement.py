"""Camera–laser agreement and determinism of the simulated world on the test stand-ins (calibration worlds).

Agreement: the share of scan points projected into the image (depth > 1 m) that land on a pixel of their own class
(all in-image points, class edges included: real KITTI scans agree with the hand labels on 91–93 % of them), and
the same share over points at least 3 px inside a class region. Determinism: each frame built a second time by a
fresh drive gives identical image, labels and scan bytes. Mean ± Student-t 95 % over frames.

    .venv/bin/python benchmarks/world_agreement.py --seeds 2000 2010 --frames 0 10
"""
from __future__ import annotations

import argparse

import numpy as np
from scipy import stats
from tqdm import tqdm

STAND_INS = ("drive-0021", "drive-0038", "drive-0043", "drive-0059", "drive-0071", "drive-0093", "drive-0095")


def agreement(frame) -> tuple[float, float]:
    """(all in-image points, points ≥ 3 px inside a class region): share landing on a pixel of their own class."""
    labels = frame.labels
    h, w = labels.shape
    uv, depth = frame.calib.velo_to_image(frame.points[:, :3].astype(np.float64))
    u, v = np.round(uv[:, 0]).astype(int), np.round(uv[:, 1]).astype(int)
    inside = (depth > 1) & (u >= 3) & (u < w - 3) & (v >= 3) & (v < h - 3)
    u, v, own = u[inside], v[inside], frame.point_labels[inside]
    hit = labels[v, u] == own
    window = np.stack([labels[v + dv, u + du] for dv in range(-3, 4) for du in range(-3, 4)])
    interior = np.all(window == window[0], axis=0)
    return float(hit.mean()), float(hit[interior].mean())


def interval(values) -> str:
    values = np.asarray(values, float)
    half = stats.t.ppf(0.975, len(values) - 1) * values.std(ddof=1) / np.sqrt(len(values))
    return f"{values.mean():.4f} ± {half:.4f} (n={len(values)}, min {values.min():.4f})"


def main():
    from cqp_env.sources.synthetic import SyntheticDrive  # noqa: PLC0415

    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--seeds", type=int, nargs="+", default=[2000, 2010])
    parser.add_argument("--frames", type=int, nargs="+", default=[0, 10])
    parser.add_argument("--profiles", nargs="+", default=list(STAND_INS))
    args = parser.parse_args()
    found, same = [], True
    for profile in tqdm(args.profiles, desc="stand-ins"):
        for seed in args.seeds:
            for index in args.frames:
                frame = SyntheticDrive(profile, seed=seed).frame(index)
                again = SyntheticDrive(profile, seed=seed).frame(index)
                same &= all(getattr(frame, k).tobytes() == getattr(again, k).tobytes()
                            for k in ("image", "labels", "points", "point_labels"))
                found.append(agreement(frame))
    print(f"stand-ins {args.profiles}, worlds {args.seeds}, frames {args.frames}")
    print(f"agreement, all in-image points: {interval([a for a, _ in found])}")
    print(f"agreement, ≥ 3 px inside a class region: {interval([b for _, b in found])}")
    print(f"deterministic (each frame built twice, identical bytes): {same}")


if __name__ == "__main__":
    main()
